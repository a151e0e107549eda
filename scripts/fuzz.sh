#!/usr/bin/env bash
# Fuzzes the parsers of user input: the study manifest (fuzz/manifest_fuzz.cpp) and the
# arm file (fuzz/arm_fuzz.cpp), each with libFuzzer under AddressSanitizer + UBSan.
#
#   bash scripts/fuzz.sh [SECONDS] [JOBS]    (defaults: 60 seconds per target, 1 job)
#
# Builds the `fuzz` preset (clang; build/fuzz) when needed, seeds each corpus with the repository's
# own manifests and arm files (and tests/data/bad/ when present), runs each target for SECONDS,
# and prints per target the executions, the corpus size and whether it found anything. A finding
# (crash, leak, undefined behaviour, uncaught exception, timeout) leaves its input in
# build/fuzz/findings/<target>/ (replay: build/fuzz/fuzz/<target> FILE) and makes the script exit 1.
# The corpora persist in build/fuzz/corpus/, so later runs start where earlier ones stopped.
set -euo pipefail

SECONDS_PER_TARGET=${1:-60}
JOBS=${2:-1}
ROOT=$(cd "$(dirname "$0")/.." && pwd)
BUILD="$ROOT/build/fuzz"
[[ "$SECONDS_PER_TARGET" =~ ^[0-9]+$ && "$SECONDS_PER_TARGET" -ge 1 ]] ||
  { echo "fuzz.sh: SECONDS must be a positive integer, got '$SECONDS_PER_TARGET'" >&2; exit 2; }
[[ "$JOBS" =~ ^[0-9]+$ && "$JOBS" -ge 1 ]] ||
  { echo "fuzz.sh: JOBS must be a positive integer, got '$JOBS'" >&2; exit 2; }
command -v clang++ >/dev/null || { echo "fuzz.sh: clang++ is missing (bash scripts/setup.sh)" >&2; exit 1; }

cd "$ROOT"
cmake --preset fuzz >/dev/null
cmake --build --preset fuzz --target manifest_fuzz arm_fuzz

status=0
for target in manifest_fuzz arm_fuzz; do
  corpus="$BUILD/corpus/$target"
  findings="$BUILD/findings/$target"
  mkdir -p "$corpus" "$findings"
  if [[ $target == manifest_fuzz ]]; then
    seeds=(configs/quickstart.json configs/paper/*.json research/trials/*.json)
  else
    seeds=(configs/arms/*.json)
  fi
  for f in "${seeds[@]}"; do [[ -f $f ]] && cp "$f" "$corpus/seed-$(basename "$f")"; done
  if [[ -d tests/data/bad ]]; then
    for f in tests/data/bad/*; do [[ -f $f ]] && cp "$f" "$corpus/bad-$(basename "$f")"; done
  fi
  log="$BUILD/$target.log"
  parallel=()
  [[ $JOBS -gt 1 ]] && parallel=(-jobs="$JOBS" -workers="$JOBS")
  rm -f "$BUILD"/fuzz-*.log  # the per-job logs of -jobs > 1 (written in the working directory)
  set +e
  # -max_len 16384: manifests are small; -timeout 10 s per input; -rss_limit 2 GiB.
  (cd "$BUILD" && ASAN_OPTIONS=detect_leaks=1 UBSAN_OPTIONS=halt_on_error=1:print_stacktrace=1 \
    "$BUILD/fuzz/$target" "$corpus" -dict="$ROOT/fuzz/json.dict" -max_len=16384 -timeout=10 \
    -rss_limit_mb=2048 -max_total_time="$SECONDS_PER_TARGET" "${parallel[@]}" \
    -artifact_prefix="$findings/" -print_final_stats=1 >"$log" 2>&1)
  rc=$?
  set -e
  # One process: its own log has the final stats; with -jobs, each job's fuzz-N.log has its own.
  stats=("$log")
  [[ $JOBS -gt 1 ]] && stats=("$BUILD"/fuzz-*.log)
  runs=$(grep -h "stat::number_of_executed_units" "${stats[@]}" 2>/dev/null |
    awk '{s += $2} END {print s + 0}')
  found=$(find "$findings" -type f | wc -l)
  echo "$target: $runs executions in ${SECONDS_PER_TARGET} s, corpus $(find "$corpus" -type f | wc -l) inputs, findings: $found (exit $rc; log $log)"
  if [[ $rc -ne 0 || $found -ne 0 ]]; then
    status=1
    grep -h -m 5 -E "ERROR|SUMMARY|runtime error|uncaught" "$log" || true
  fi
done
exit $status
