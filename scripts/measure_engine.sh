#!/usr/bin/env bash
# Measures the study engine's figures: its overhead over bare trials, the speed-up of
# --jobs 2 over --jobs 1, and the sizes of results.h5 and of one N = 2,000 checkpoint.
#
#   bash scripts/measure_engine.sh [REPEATS] [ITERATIONS]     (defaults 3 and 20000)
#
# Every timing is the median of REPEATS wall-clock runs; the machine is shared, so compare the
# ratios printed here (measured in one window), not absolute times across runs. Needs a Release
# build (make build).
set -euo pipefail

REPEATS=${1:-3}
ITERATIONS=${2:-20000}
ROOT=$(cd "$(dirname "$0")/.." && pwd)
BIN="$ROOT/build/release/cli/xcsf-arm"
WORK=$(mktemp -d /tmp/xcsfarm_measure.XXXXXX)
trap 'rm -rf "$WORK"' EXIT
[[ -x "$BIN" ]] || { echo "no Release build at $BIN (run: make build)" >&2; exit 1; }

# The paper's trial settings (N = 2,000, offline tests of 1,000 tasks every 10,000 iterations),
# shortened to ITERATIONS.
study() {  # name trials
  cat <<EOF
{"study": "$1", "seed": 1, "trials": $2, "base": {"iterations": $ITERATIONS, "xcsf": {"max_population": 2000}}}
EOF
}
study two 2 >"$WORK/two.json"
study four 4 >"$WORK/four.json"

now() { date +%s.%N; }
median() { sort -g | awk '{a[NR]=$1} END {print (NR % 2) ? a[(NR+1)/2] : (a[NR/2] + a[NR/2+1]) / 2}'; }
timed() {  # command...: prints wall seconds
  local t0 t1
  t0=$(now)
  "$@" >/dev/null 2>&1
  t1=$(now)
  awk -v a="$t0" -v b="$t1" 'BEGIN {printf "%.2f", b - a}' 
}

# The bare trials run with the seeds the study gives its trials (read from its trial files), so
# both sides compute the same two trials.
"$BIN" run "$WORK/two.json" --out "$WORK/seeds" --jobs 1 --quiet >/dev/null
for t in 0 1; do
  seed=$(h5dump -a /seed "$WORK/seeds/trials/base/trial-00$t.h5" | awk '/\(0\):/ {print $2}')
  echo "{\"iterations\": $ITERATIONS, \"seed\": $seed, \"xcsf\": {\"max_population\": 2000}}" \
    >"$WORK/trial$t.json"
done
two_trials() {
  "$BIN" trial --config "$WORK/trial0.json" && "$BIN" trial --config "$WORK/trial1.json"
}
study_run() {  # manifest jobs
  rm -rf "$WORK/out"
  "$BIN" run "$1" --out "$WORK/out" --jobs "$2" --quiet
}

declare -a bare engine jobs1 jobs2
for ((r = 0; r < REPEATS; ++r)); do
  bare+=("$(timed two_trials)")
  engine+=("$(timed study_run "$WORK/two.json" 1)")
  jobs1+=("$(timed study_run "$WORK/four.json" 1)")
  jobs2+=("$(timed study_run "$WORK/four.json" 2)")
done
m_bare=$(printf '%s\n' "${bare[@]}" | median)
m_engine=$(printf '%s\n' "${engine[@]}" | median)
m_jobs1=$(printf '%s\n' "${jobs1[@]}" | median)
m_jobs2=$(printf '%s\n' "${jobs2[@]}" | median)

# Sizes: results.h5 of the 4-trial study (left by the last run) and the largest checkpoint of
# one trial (copied whenever it changes while the trial runs).
results_size=$(stat -c %s "$WORK/out/results.h5")
rm -rf "$WORK/ckpt"
"$BIN" run "$WORK/two.json" --out "$WORK/ckpt" --jobs 1 --trials 0 --quiet &
pid=$!
largest=0
while kill -0 "$pid" 2>/dev/null; do
  for f in "$WORK"/ckpt/trials/*/trial-000.ckpt; do
    [[ -f "$f" ]] || continue
    s=$(stat -c %s "$f" 2>/dev/null || echo 0)
    ((s > largest)) && largest=$s
  done
  sleep 0.2
done
wait "$pid"

cat <<EOF
engine measurements ($REPEATS repeats, medians; $ITERATIONS iterations per trial, N = 2000,
offline tests of 1000 tasks every 10000 iterations; $(nproc) cores; load before: $(cut -d' ' -f1-3 /proc/loadavg))
  two 'xcsf-arm trial' runs, one after the other     ${m_bare} s   (${bare[*]})
  a study of the same 2 trials, --jobs 1              ${m_engine} s   (${engine[*]})
  engine overhead                                     $(awk -v a="$m_engine" -v b="$m_bare" 'BEGIN {printf "%.1f", (a / b - 1) * 100}') %
  a study of 4 trials, --jobs 1                       ${m_jobs1} s   (${jobs1[*]})
  the same, --jobs 2                                  ${m_jobs2} s   (${jobs2[*]})
  speed-up of --jobs 2                                $(awk -v a="$m_jobs1" -v b="$m_jobs2" 'BEGIN {printf "%.2f", a / b}')
  results.h5 of the 4-trial study                     $results_size bytes
  largest checkpoint of one trial                     $largest bytes
EOF
