#!/usr/bin/env bash
# Fuzzes Atoll's readers with libFuzzer under ASan + UBSan (docs/robustness.md):
#   bash scripts/fuzz.sh [SECONDS_PER_TARGET] [TARGET...]     (default 30 s; targets: all of
#   scene island erosion ply vdb). Builds build-san/ first (scripts/build_sanitized.sh).
# For each target: runs every input of tests/fuzz/regressions/<target>/ once, then fuzzes for
# SECONDS from a working copy of tests/fuzz/corpus/<target> in build-san/fuzz-corpus/<target>
# (new inputs stay there, never in tests/). Findings (crashes, sanitizer reports, time-outs,
# memory exhaustion) go to build-san/fuzz-artifacts/<target>/; logs to build-san/fuzz-logs/.
# Exits non-zero, naming the inputs and artifacts, if anything was found.
set -euo pipefail
cd "$(dirname "$0")/.."
SECS="${1:-30}"
[ $# -gt 0 ] && shift
ALL=(scene island erosion ply vdb)
TARGETS=("$@")
[ ${#TARGETS[@]} -eq 0 ] && TARGETS=("${ALL[@]}")
BUILD="${ATOLL_SAN_BUILD_DIR:-build-san}"
ROOT="$PWD"

bash scripts/build_sanitized.sh >/dev/null

# One report per finding; time-outs and leaks are findings too. OpenVDB, TBB and the other
# system libraries are not instrumented, which ASan and UBSan tolerate.
# intercept_tls_get_addr=0: LLVM 14's LeakSanitizer misreads the dynamic TLS of threads of
# dlopen'ed libraries (Embree's) under glibc 2.36 and crashes at exit ("Tracer caught signal 11");
# leak detection itself stays on.
export ASAN_OPTIONS="${ASAN_OPTIONS:-halt_on_error=1:abort_on_error=1:print_stacktrace=1:detect_leaks=1:symbolize=1:intercept_tls_get_addr=0}"
export UBSAN_OPTIONS="${UBSAN_OPTIONS:-halt_on_error=1:print_stacktrace=1:symbolize=1}"
if [ -f tests/fuzz/lsan.supp ]; then
  export LSAN_OPTIONS="${LSAN_OPTIONS:-suppressions=$ROOT/tests/fuzz/lsan.supp:print_suppressions=0}"
fi

COMMON=(-timeout=10 -rss_limit_mb=4096 -malloc_limit_mb=4096)
LOGS="$BUILD/fuzz-logs"
mkdir -p "$LOGS"
findings=()

# The first line of a libFuzzer/sanitizer report in a log (what went wrong).
summary() {
  grep -m1 -E "^==[0-9]+==ERROR|runtime error:|ERROR: libFuzzer|SUMMARY:|Segmentation fault|deadly signal" "$1" \
    | cut -c1-200 || true
}

for t in "${TARGETS[@]}"; do
  bin="$BUILD/bin/fuzz_$t"
  if [ ! -x "$bin" ]; then
    echo "fuzz: no target '$t' (have: ${ALL[*]})" >&2
    exit 2
  fi
  art="$BUILD/fuzz-artifacts/$t"
  work="$BUILD/fuzz-corpus/$t"
  mkdir -p "$art" "$work"
  # Seed the working corpus (files already there, from earlier runs, are kept).
  if [ -d "tests/fuzz/corpus/$t" ]; then
    cp -n tests/fuzz/corpus/"$t"/* "$work"/ 2>/dev/null || true
  fi
  extra=()
  case "$t" in scene|island|erosion) extra+=(-dict=tests/fuzz/scene.dict) ;; esac

  # 1. Regression inputs, each once, in its own process so that one finding does not hide others.
  nreg=0; nbad=0
  if [ -d "tests/fuzz/regressions/$t" ]; then
    for f in tests/fuzz/regressions/"$t"/*; do
      [ -f "$f" ] || continue
      nreg=$((nreg + 1))
      log="$LOGS/$t-regression-$(basename "$f").log"
      if ! timeout -s KILL 300 "$bin" "${COMMON[@]}" -artifact_prefix="$art/regression-" "$f" >"$log" 2>&1; then
        nbad=$((nbad + 1))
        findings+=("$t: regression input $f fails: $(summary "$log") (log: $log)")
      fi
    done
  fi
  echo "== fuzz_$t: $nreg regression inputs, $nbad failing"

  # 2. Fuzzing.
  log="$LOGS/$t.log"
  # slow-unit-* are inputs libFuzzer found slower than 10 s without reaching the timeout: listed,
  # not failures (under ASan and a loaded machine a legitimate run can take that long).
  count_artifacts() { ls "$art" | grep -v '^regression-' | grep -vc '^slow-unit-' || true; }
  slow_before=$(ls "$art" | grep -c '^slow-unit-' || true)
  before=$(count_artifacts)
  set +e
  # The watchdog allows a second per corpus file for libFuzzer's first pass over a grown corpus.
  timeout -s KILL $((SECS * 2 + 300 + $(ls "$work" | wc -l))) "$bin" "${COMMON[@]}" "${extra[@]}" -max_total_time="$SECS" \
    -print_final_stats=1 -artifact_prefix="$art/" "$work" >"$log" 2>&1
  rc=$?
  set -e
  runs=$(grep -m1 -o "stat::number_of_executed_units: *[0-9]*" "$log" | grep -o "[0-9]*$" || true)
  rate=$(grep -m1 -o "stat::average_exec_per_sec: *[0-9]*" "$log" | grep -o "[0-9]*$" || true)
  cov=$(grep -E "^#[0-9]+" "$log" | tail -1 | grep -o "cov: [0-9]*" || true)
  echo "   fuzzed ${SECS}s: ${runs:-?} executions, ${rate:-?}/s, ${cov:-cov: ?}, corpus $(ls "$work" | wc -l) files (exit $rc)"
  if [ "$rc" -ne 0 ]; then
    new=$(ls -t "$art" | grep -v '^regression-' | head -1 || true)
    findings+=("$t: fuzzing found: $(summary "$log"); artifact: ${new:+$art/$new} (log: $log)")
  elif [ "$(count_artifacts)" -gt "$before" ]; then
    findings+=("$t: new artifacts in $art (log: $log)")
  fi
  slow_after=$(ls "$art" | grep -c '^slow-unit-' || true)
  if [ "$slow_after" -gt "$slow_before" ]; then
    echo "   slow inputs (over 10 s, not a timeout): $((slow_after - slow_before)) new in $art/slow-unit-*"
  fi
done

if [ ${#findings[@]} -gt 0 ]; then
  echo "fuzz: FOUND ${#findings[@]} problem(s):"
  for f in "${findings[@]}"; do echo "  - $f"; done
  echo "Reproduce one with: $BUILD/bin/fuzz_<target> <input or artifact> (see docs/robustness.md)"
  exit 1
fi
echo "fuzz: nothing found"
