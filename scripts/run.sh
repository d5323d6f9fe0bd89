#!/usr/bin/env bash
# Builds cdnc and starts the dashboard on http://127.0.0.1:8080 (installs what it needs first).
# Extra arguments go to cdnc-server, e.g. scripts/run.sh --port 9000.
set -euo pipefail
cd "$(dirname "$0")/.."

scripts/install-deps.sh build
npm ci --no-audit --no-fund --omit=dev   # uPlot, copied into web/vendor
cmake -S . -B build -DCMAKE_BUILD_TYPE=Release
cmake --build build -j"$(nproc)" --target cdnc cdnc-server
echo "dashboard: the \"listening on\" line below gives its address (default http://127.0.0.1:8080; Ctrl-C stops it)"
# Runs are kept in data/ (SQLite) across restarts; --data-dir "" keeps them in memory.
exec build/server/cdnc-server --web-root "$PWD/web" --data-dir "$PWD/data" "$@"
