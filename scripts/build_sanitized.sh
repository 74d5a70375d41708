#!/usr/bin/env bash
# Configures (once) and builds the sanitizer + fuzzing build into build-san/ (or
# $ATOLL_SAN_BUILD_DIR): clang, ASan + UBSan on everything, the libFuzzer targets of tests/fuzz,
# the native tests; no Python module, no benchmarks. Incremental. See docs/robustness.md.
set -euo pipefail
cd "$(dirname "$0")/.."
BUILD="${ATOLL_SAN_BUILD_DIR:-build-san}"
JOBS="${ATOLL_JOBS:-$(nproc)}"
if [ ! -f "$BUILD/CMakeCache.txt" ]; then
  CXX="${ATOLL_SAN_CXX:-clang++}" cmake -S . -B "$BUILD" -DCMAKE_BUILD_TYPE=Release \
    -DATOLL_WERROR="${ATOLL_WERROR:-OFF}" -DATOLL_SANITIZE=ON -DATOLL_FUZZ=ON \
    -DATOLL_BUILD_PYTHON=OFF -DATOLL_BUILD_BENCHMARKS=OFF -DATOLL_BUILD_TESTS=ON >/dev/null
fi
cmake --build "$BUILD" -j "$JOBS" "$@"
