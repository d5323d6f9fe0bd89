#!/usr/bin/env bash
# Installs the Debian 12 packages cdnc needs, skipping those already present.
#   scripts/install-deps.sh build   compiler, libraries, Node.js (to build and run)
#   scripts/install-deps.sh test    the above plus Chromium, podman and friends (to test)
set -euo pipefail

# libmujoco-dev's CMake config calls find_dependency(OpenGL) (for MuJoCo's viewer, which cdnc does
# not use) without the package depending on it: libgl-dev and libopengl-dev let it configure.
build_packages=(cmake g++ make pkg-config libcpp-httplib-dev nlohmann-json3-dev libspdlog-dev libeigen3-dev libpagmo-dev
                libsqlite3-dev libmujoco-dev libgl-dev libopengl-dev doctest-dev nodejs npm python3)
test_packages=(chromium podman buildah runc debootstrap curl python3-jsonschema
               python3-prometheus-client openssl clang-14 libclang-rt-14-dev slurm-wlm munge python3-yaml
               # the Python client's tests: a venv, an offline pip install, the notebook example
               python3-venv python3-pip python3-setuptools python3-wheel python3-nbconvert
               python3-ipykernel python3-pandas python3-matplotlib
               # the client's annotations: mypy --strict (tests/client, client.types)
               mypy
               # tests/golden: SciPy's L-BFGS-B checks the MPC plans (check_mpc.py)
               python3-scipy

               # a second CPU-bound job beside the suite (issue 17)
               stress-ng)

case "${1:-build}" in
  build) wanted=("${build_packages[@]}") ;;
  test) wanted=("${build_packages[@]}" "${test_packages[@]}") ;;
  *) echo "usage: $0 build|test" >&2; exit 2 ;;
esac

# A Node.js from elsewhere (e.g. NodeSource, which bundles npm) conflicts with Debian's npm.
if command -v node >/dev/null && command -v npm >/dev/null; then
  wanted=("${wanted[@]/#nodejs/}")
  wanted=("${wanted[@]/#npm/}")
fi

missing=()
for package in "${wanted[@]}"; do
  [ -n "$package" ] || continue
  dpkg-query -W -f='${Status}' "$package" 2>/dev/null | grep -q 'install ok installed' || missing+=("$package")
done
[ ${#missing[@]} -eq 0 ] && exit 0

echo "installing: ${missing[*]}"
sudo=()
[ "$(id -u)" -eq 0 ] || sudo=(sudo)
"${sudo[@]}" apt-get update -qq
DEBIAN_FRONTEND=noninteractive "${sudo[@]}" apt-get install -y -qq --no-install-recommends "${missing[@]}"
