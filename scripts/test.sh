#!/usr/bin/env bash
# Builds everything and runs every test: unit, golden, CLI, fuzz corpus, endpoint, browser
# (headless Chromium) and the container image (podman). Then, each in a build directory of its
# own, the unit, golden, fuzz and endpoint tests under AddressSanitizer + UBSan (clang, with the
# libFuzzer target run for CDNC_FUZZ_SECONDS, 60 by default), and the unit and endpoint tests
# under ThreadSanitizer. Any sanitizer report fails the run, also one from a cdnc-server started
# by a test. Installs what it needs first; ctest prints each summary.
#
# Extra arguments go to the first ctest, e.g. scripts/test.sh -LE container to skip the image.
# CDNC_SANITIZERS=0 skips the sanitizer builds.
set -euo pipefail
cd "$(dirname "$0")/.."

scripts/install-deps.sh test
npm ci --no-audit --no-fund              # uPlot and playwright-core
jobs="$(nproc)"

cmake -S . -B build -DCMAKE_BUILD_TYPE=Release
cmake --build build -j"$jobs"
(cd build && ctest --output-on-failure "$@")

[ "${CDNC_SANITIZERS:-1}" = 0 ] && exit 0

# Stop at the first report, with an exit status that says which sanitizer it was; the endpoint
# harness also looks for reports in each server's log.
export ASAN_OPTIONS="halt_on_error=1:exitcode=86:detect_leaks=1:strict_string_checks=1"
export UBSAN_OPTIONS="halt_on_error=1:exitcode=87:print_stacktrace=1"
export LSAN_OPTIONS="exitcode=89"
export TSAN_OPTIONS="halt_on_error=1:exitcode=88:second_deadlock_stack=1"

sanitized=(-DCMAKE_BUILD_TYPE=RelWithDebInfo -DCDNC_BUILD_BENCH=OFF)
cmake -S . -B build-asan "${sanitized[@]}" -DCMAKE_CXX_COMPILER=clang++-14 \
      -DCDNC_SANITIZE=address,undefined -DCDNC_FUZZ=ON -DCDNC_FUZZ_SECONDS="${CDNC_FUZZ_SECONDS:-60}"
cmake --build build-asan -j"$jobs"
# One test at a time: the capacity tests time a stalled reader and 300 streams, and a sanitized
# neighbour on the other core made the write-timeout check miss (seen once under ASan).
(cd build-asan && ctest --output-on-failure -R '^(unit|golden|fuzz|endpoint)')

cmake -S . -B build-tsan "${sanitized[@]}" -DCDNC_SANITIZE=thread
cmake --build build-tsan -j"$jobs"
(cd build-tsan && ctest --output-on-failure -R '^(unit|endpoint)')
