#!/usr/bin/env bash
# The Google Benchmark suite in one command, with one JSON report:
#
#   bash scripts/bench.sh [REPETITIONS] [REPORT.json] [FILTER]    (defaults 5, results/bench.json, all)
#   make bench                                                     (the same with the defaults)
#
# Runs bench/xcsfarm_bench (arm: kinematics, pseudoinverse, controller step),
# bench/xcsfarm_learners_bench (XCSF on synthetic data: matching for n = 2, 3, 7 at N = 500, 2,000,
# 8,000; RLS update; learning iteration) and bench/xcsfarm_engine_bench (populations learnt by goal
# babbling on the arm: control step, local models, learning iteration, offline test of 1,000
# tasks, whole 20,000-iteration trial; scaling in N and in the joints), each benchmark REPETITIONS
# times, and writes the medians (with mean, standard deviation and coefficient of variation) of all
# three into REPORT.json, with the machine, the git commit and the date; then prints the medians as
# a table. FILTER is a regular expression on benchmark names (Google Benchmark's
# --benchmark_filter). The machine is shared: compare ratios from one report, not absolute times
# across reports. Needs a Release build (make build). Takes about 10 minutes with 3 repetitions.
set -euo pipefail

REPETITIONS=${1:-5}
ROOT=$(cd "$(dirname "$0")/.." && pwd)
REPORT=${2:-$ROOT/results/bench.json}
FILTER=${3:-.}
BENCH="$ROOT/build/release/bench"
for b in xcsfarm_bench xcsfarm_learners_bench xcsfarm_engine_bench; do
  [[ -x "$BENCH/$b" ]] || { echo "no Release benchmark at $BENCH/$b (run: make build)" >&2; exit 1; }
done
[[ "$REPETITIONS" =~ ^[1-9][0-9]*$ ]] || { echo "REPETITIONS must be a positive integer" >&2; exit 2; }
WORK=$(mktemp -d /tmp/xcsfarm_bench.XXXXXX)
trap 'rm -rf "$WORK"' EXIT
mkdir -p "$(dirname "$REPORT")"

for b in xcsfarm_bench xcsfarm_learners_bench xcsfarm_engine_bench; do
  echo "== $b" >&2
  "$BENCH/$b" --benchmark_filter="$FILTER" --benchmark_repetitions="$REPETITIONS" \
    --benchmark_report_aggregates_only=true --benchmark_out="$WORK/$b.json" \
    --benchmark_out_format=json >&2
done

commit=$(git -C "$ROOT" rev-parse --short=12 HEAD 2>/dev/null || echo unknown)
dirty=$(git -C "$ROOT" status --porcelain 2>/dev/null | grep -q . && echo true || echo false)
/usr/bin/python3 - "$WORK" "$REPORT" "$commit" "$dirty" "$REPETITIONS" <<'PY'
import json, os, platform, sys, time
work, report, commit, dirty, reps = sys.argv[1:]
merged = {"format": "xcsf-arm benchmark report", "commit": commit, "dirty": dirty == "true",
          "date": time.strftime("%Y-%m-%dT%H:%M:%S%z"), "repetitions": int(reps),
          "machine": {"host": platform.node(), "cpus": os.cpu_count(),
                      "load_average": os.getloadavg()}, "suites": {}}
rows = []
for name in ("xcsfarm_bench", "xcsfarm_learners_bench", "xcsfarm_engine_bench"):
    path = os.path.join(work, name + ".json")
    if not os.path.exists(path) or os.path.getsize(path) == 0:
        continue  # FILTER matched none of this suite's benchmarks
    with open(path) as f:
        data = json.load(f)
    merged["machine"].setdefault("context", data["context"])
    merged["suites"][name] = data["benchmarks"]
    for b in data["benchmarks"]:
        # With one repetition there are no aggregates: the run itself is the median.
        if b.get("aggregate_name") == "median" or (int(reps) == 1 and b.get("run_type") == "iteration"):
            rows.append((b["run_name"], b["real_time"], b["cpu_time"], b["time_unit"],
                         {k: v for k, v in b.items() if k in
                          ("macro", "models", "matched", "time_per_field", "reach", "mean_steps")}))
tmp = report + ".tmp"
with open(tmp, "w") as f:
    json.dump(merged, f, indent=1)
os.replace(tmp, report)
print(f"{'benchmark (median of %s)' % reps:<58} {'real':>12} {'cpu':>12}  counters")
for name, real, cpu, unit, counters in rows:
    extra = " ".join(f"{k}={v:.4g}" for k, v in counters.items())
    print(f"{name:<58} {real:>10.4g}{unit:>2} {cpu:>10.4g}{unit:>2}  {extra}")
print(f"report: {report}")
PY
