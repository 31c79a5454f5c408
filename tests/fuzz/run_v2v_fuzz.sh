#!/usr/bin/env bash
# Runs the V2V decoder's fuzz target for a bounded time from a fresh seed corpus.
#   run_v2v_fuzz.sh FUZZER|- SEED_TOOL WORK_DIR SECONDS [extra libFuzzer flags]
# Exit 0: no crash, no sanitizer report; 77: no fuzzer built (no clang); else the fuzzer's code,
# with the crashing input left in WORK_DIR/crash-* (reproduce: FUZZER WORK_DIR/crash-...).
set -euo pipefail
fuzzer=$1 seeds=$2 work=$3 seconds=$4
shift 4
if [ "$fuzzer" = - ]; then
  echo "SKIP: clang++ with libFuzzer was not found at configure time (Debian: clang libclang-rt-14-dev)"
  exit 77
fi
fuzzer=$(realpath "$fuzzer") seeds=$(realpath "$seeds")
rm -rf "$work"
mkdir -p "$work/corpus"
"$seeds" "$work/seeds"
cd "$work"
# -max_len 512: a V2V sample is at most 188 B, a corrupt one may be longer. The corpus folder
# gets what the run finds; the seeds stay as they were.
status=0
"$fuzzer" -max_len=512 -max_total_time="$seconds" -print_final_stats=1 -timeout=30 \
  -rss_limit_mb=2048 "$@" corpus seeds >fuzz.log 2>&1 || status=$?
grep -E "^(#[0-9]+[[:space:]]+(INITED|DONE)|stat::|==[0-9]+==|SUMMARY)" fuzz.log || true
if [ "$status" -ne 0 ]; then
  echo "FAIL: the fuzz target exited $status (log: $work/fuzz.log)"
  ls "$work"/crash-* "$work"/leak-* "$work"/timeout-* 2>/dev/null || true
  exit "$status"
fi
echo "PASS: $(grep -m1 -o 'stat::number_of_executed_units: [0-9]*' fuzz.log) in ${seconds} s, no crash"
