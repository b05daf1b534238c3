#!/usr/bin/env bash
# Runs each libFuzzer target of fuzz/ for SECONDS on its seed corpus (fuzz/corpus/NAME, copied
# into BUILD/corpus/NAME, which keeps what the runs add) and prints executions and coverage.
# Exit 1 when any target found a crash, a sanitizer report, a leak or a hang (input > 10 s);
# the input that did it is in BUILD/artifacts.
set -uo pipefail
build=${1:?usage: run-fuzzers.sh BUILD_DIR SECONDS}
seconds=${2:?usage: run-fuzzers.sh BUILD_DIR SECONDS}
root=$(cd "$(dirname "$0")/.." && pwd)
mkdir -p "$build/artifacts" "$build/logs"
failed=0
printf '%-12s %10s %8s %8s %8s  %s\n' target executions "exec/s" cov features result
for name in config scenario sweep json_inputs store; do
  corpus="$build/corpus/$name"
  mkdir -p "$corpus"
  cp -n "$root/fuzz/corpus/$name"/* "$corpus"/ 2>/dev/null || true
  log="$build/logs/$name.log"
  ( cd "$build" && UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1 \
      "./fuzz/${name}_fuzzer" -max_total_time="$seconds" -timeout=10 -rss_limit_mb=4096 \
      -print_final_stats=1 -artifact_prefix="artifacts/$name-" "corpus/$name" ) > "$log" 2>&1
  code=$?
  runs=$(sed -n 's/^stat::number_of_executed_units: *//p' "$log" | tail -1)
  rate=$(sed -n 's/^stat::average_exec_per_sec: *//p' "$log" | tail -1)
  cov=$(grep -o 'cov: [0-9]*' "$log" | tail -1 | cut -d' ' -f2)
  ft=$(grep -o 'ft: [0-9]*' "$log" | tail -1 | cut -d' ' -f2)
  result=ok
  if [ "$code" -ne 0 ]; then result="FAILED (exit $code, see $log)"; failed=1; fi
  printf '%-12s %10s %8s %8s %8s  %s\n' "$name" "${runs:--}" "${rate:--}" "${cov:--}" "${ft:--}" "$result"
done
exit $failed
