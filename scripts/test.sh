#!/usr/bin/env bash
# Builds everything and runs every test: unit, golden, endpoint, browser (headless Chromium)
# and the container image (podman). Installs what it needs first; ctest prints the summary.
# Extra arguments go to ctest, e.g. scripts/test.sh -LE container to skip the image.
set -euo pipefail
cd "$(dirname "$0")/.."

scripts/install-deps.sh test
npm ci --no-audit --no-fund              # uPlot and playwright-core
cmake -S . -B build -DCMAKE_BUILD_TYPE=Release
cmake --build build -j"$(nproc)"
cd build
ctest --output-on-failure "$@"
