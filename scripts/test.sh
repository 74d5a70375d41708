#!/usr/bin/env bash
# Runs every Atoll test: the style checks (clang-format, ruff), native (ctest), Python API (pytest)
# and Blender (pytest under bpy 4.5), then the sanitizer build's native tests and a short fuzzing
# run (skip those two with ATOLL_SKIP_SANITIZED=1). Does its own setup and builds first.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
echo "== style (scripts/lint.sh: clang-format, ruff)"
bash scripts/lint.sh
bash scripts/build.sh
echo "== native tests (ctest)"
ctest --test-dir "${ATOLL_BUILD_DIR:-build}" --output-on-failure -j 2
echo "== Python and Blender tests (pytest)"
.venv/bin/python -m pytest tests/python tests/blender -q -p no:cacheprovider "$@"
# The sanitizer build (clang, ASan + UBSan): its native tests, then a short fuzzing run of every
# target (docs/robustness.md). ATOLL_SKIP_SANITIZED=1 skips both, for quick local runs.
if [ "${ATOLL_SKIP_SANITIZED:-0}" != "1" ]; then
  echo "== sanitizer build (build-san: clang, ASan + UBSan)"
  bash scripts/build_sanitized.sh
  echo "== native tests under ASan + UBSan (ctest)"
  # intercept_tls_get_addr=0: LLVM 14's LeakSanitizer misreads the dynamic TLS of threads of
  # dlopen'ed libraries (Embree's) under glibc 2.36 and crashes at exit ("Tracer caught signal 11");
  # leak detection itself stays on.
  ASAN_OPTIONS="${ASAN_OPTIONS:-halt_on_error=1:abort_on_error=1:print_stacktrace=1:detect_leaks=1:intercept_tls_get_addr=0}" \
  UBSAN_OPTIONS="${UBSAN_OPTIONS:-halt_on_error=1:print_stacktrace=1}" \
    ctest --test-dir "${ATOLL_SAN_BUILD_DIR:-build-san}" --output-on-failure -j 2
  echo "== the bad-input corpus through the sanitizer build's CLI"
  ASAN_OPTIONS="${ASAN_OPTIONS:-halt_on_error=1:abort_on_error=1:print_stacktrace=1:detect_leaks=1:intercept_tls_get_addr=0}" \
  UBSAN_OPTIONS="${UBSAN_OPTIONS:-halt_on_error=1:print_stacktrace=1}" \
  ATOLL_CLI="${ATOLL_SAN_BUILD_DIR:-build-san}/bin/atoll" ATOLL_SKIP_PYTHON_API=1 ATOLL_BAD_INPUT_TIME_LIMIT=20 \
  ATOLL_BAD_INPUT_MEMORY_GB=0 .venv/bin/python -m pytest tests/python/test_bad_inputs.py -q -p no:cacheprovider -k test_cli_refuses
  echo "== fuzzing, 20 s per target (scripts/fuzz.sh)"
  bash scripts/fuzz.sh 20
fi
