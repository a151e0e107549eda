#!/usr/bin/env bash
# scripts/bench.sh end to end on two quick benchmarks (one repetition, then two), its JSON report
# read back, and analysis/plot_bench.py drawing from it; bad input to both exits 2.
#   check_bench.sh SOURCE_DIR BENCH_DIR
set -euo pipefail
SOURCE=$1
BENCH_DIR=$2
WORK=$(mktemp -d /tmp/xcsfarm_check_bench.XXXXXX)
trap 'rm -rf "$WORK"' EXIT
# bench.sh finds the binaries under ROOT/build/release/bench: give it a tree whose build is this one.
mkdir -p "$WORK/root/build/release" "$WORK/root/scripts"
ln -s "$BENCH_DIR" "$WORK/root/build/release/bench"
cp "$SOURCE/scripts/bench.sh" "$WORK/root/scripts/"
filter='BM_ApplyPseudoinverse|BM_Matching/n:2/N:500$|BM_RlsUpdate7x3'
for reps in 1 2; do
  bash "$WORK/root/scripts/bench.sh" "$reps" "$WORK/report$reps.json" "$filter" >"$WORK/out$reps" 2>/dev/null
  grep -q "BM_ApplyPseudoinverse" "$WORK/out$reps"
  /usr/bin/python3 - "$WORK/report$reps.json" "$reps" <<'PY'
import json, sys
r = json.load(open(sys.argv[1]))
reps = int(sys.argv[2])
assert r["format"] == "xcsf-arm benchmark report" and r["repetitions"] == reps, r.get("format")
names = {b["run_name"] for suite in r["suites"].values() for b in suite}
assert names == {"BM_ApplyPseudoinverse", "BM_Matching/n:2/N:500", "BM_RlsUpdate7x3"}, names
if reps > 1:  # aggregates only, with a median for each
    medians = [b for suite in r["suites"].values() for b in suite if b.get("aggregate_name") == "median"]
    assert len(medians) == 3, medians
PY
done
/usr/bin/python3 "$SOURCE/analysis/plot_bench.py" "$WORK/report2.json" --out "$WORK/scaling.png" >/dev/null
[[ -s "$WORK/scaling.png" ]]
# Bad input: a repetition count that is not a positive integer; a file that is not a report.
if bash "$WORK/root/scripts/bench.sh" 0 "$WORK/r.json" x >/dev/null 2>&1; then exit 1; fi
echo '{"x": 1}' >"$WORK/not_a_report.json"
set +e
/usr/bin/python3 "$SOURCE/analysis/plot_bench.py" "$WORK/not_a_report.json" --out "$WORK/x.png" 2>"$WORK/err"
rc=$?
set -e
[[ $rc == 2 ]] && grep -q "not_a_report.json" "$WORK/err"
echo "bench.sh and plot_bench.py: ok"
