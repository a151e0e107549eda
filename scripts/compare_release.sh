#!/usr/bin/env bash
# Another revision against this tree on this machine, old and new binaries alternating: the
# benchmarks and, with --figures, a 2-trial subset of every configs/paper/ study, each as the ratio
# of medians old / new (above 1: this tree is faster), with the CPU named.
#
#   bash scripts/compare_release.sh REV [--rounds K] [--filter REGEX] [--steps] [--figures]
#                                       [--report FILE]
#
#   REV        a git revision (a tag, a commit): built Release into build/compare/<commit>/ from a
#              git worktree (kept for the next comparison; git worktree prune removes it)
#   --rounds   alternating rounds (default 3); each round runs old then new, the next new then old
#   --filter   benchmarks to run, a regular expression on their names (default: the offline test,
#              the learning iteration, the control step and the local models)
#   --steps    also the offline test's cost per control step from whole trials, for the paper's
#              arm in both spaces, the 3-DoF Cartesian arm and the 10- and 14-joint chains
#              (configs/arms/chain10.json, chain14.json): the CPU time of `xcsf-arm trial` with
#              2 tests of 2,000 tasks (N = 2,000, 40,000 iterations, seed 5) less that of the same
#              trial with 1 task, divided by the steps the tests took, and the learning's CPU time
#              per iteration (the 1-task trial's); a few minutes per round
#   --figures  also time `xcsf-arm run <fig>.json --trials 0,1 --jobs 2` for every configs/paper/
#              manifest (minutes per figure and round)
#   --report   the JSON report (default results/compare_release.json)
#
# This tree's build must exist (make build). The machine is shared: only ratios from one window
# mean anything, so both sides run in each round.
set -euo pipefail

usage() { sed -n '2,18p' "$0" | sed 's/^# \{0,1\}//' >&2; exit 2; }
[ $# -ge 1 ] || usage
REV=$1; shift
ROUNDS=3
FILTER='BM_OfflineTest|BM_LearningIteration|BM_ControlStep|BM_LocalModels'
FIGURES=false
STEPS=false
ROOT=$(cd "$(dirname "$0")/.." && pwd)
REPORT=$ROOT/results/compare_release.json
while [ $# -gt 0 ]; do
  case $1 in
    --rounds) ROUNDS=${2:?}; shift 2 ;;
    --filter) FILTER=${2:?}; shift 2 ;;
    --figures) FIGURES=true; shift ;;
    --steps) STEPS=true; shift ;;
    --report) REPORT=${2:?}; shift 2 ;;
    *) usage ;;
  esac
done
[[ "$ROUNDS" =~ ^[1-9][0-9]*$ ]] || { echo "--rounds must be a positive integer" >&2; exit 2; }

COMMIT=$(git -C "$ROOT" rev-parse --verify --quiet "$REV^{commit}") ||
  { echo "not a revision of this repository: $REV" >&2; exit 2; }
NEW=$ROOT/build/release
OLD_TREE=$ROOT/build/compare/${COMMIT:0:12}
OLD=$OLD_TREE/build/release
BINARIES=(xcsfarm_bench xcsfarm_learners_bench xcsfarm_engine_bench)
for b in "${BINARIES[@]}"; do
  [ -x "$NEW/bench/$b" ] || { echo "no Release build at $NEW (run: make build)" >&2; exit 1; }
done

if [ ! -d "$OLD_TREE" ]; then
  mkdir -p "$(dirname "$OLD_TREE")"
  git -C "$ROOT" worktree add --detach "$OLD_TREE" "$COMMIT" >&2
fi
echo "== building $REV (${COMMIT:0:12}) in $OLD_TREE" >&2
cmake -S "$OLD_TREE" -B "$OLD" -G Ninja -DCMAKE_BUILD_TYPE=Release -DXCSFARM_BUILD_TESTS=OFF >&2
cmake --build "$OLD" -j "$(nproc)" --target xcsf-arm "${BINARIES[@]}" >&2

WORK=$(mktemp -d /tmp/xcsfarm_compare.XXXXXX)
trap 'rm -rf "$WORK"' EXIT

# One side's run of every benchmark binary (round $1, side old|new).
bench_side() {
  local round=$1 side=$2 dir
  dir=$([ "$side" = old ] && echo "$OLD" || echo "$NEW")
  for b in "${BINARIES[@]}"; do
    echo "== round $round, $side: $b" >&2
    "$dir/bench/$b" --benchmark_filter="$FILTER" --benchmark_out="$WORK/bench-$side-$round-$b.json" \
      --benchmark_out_format=json >/dev/null
  done
}

# One side's wall time of a 2-trial subset of each paper study.
figures_side() {
  local round=$1 side=$2 dir m name out start end
  dir=$([ "$side" = old ] && echo "$OLD" || echo "$NEW")
  for m in "$ROOT"/configs/paper/*.json; do
    name=$(basename "$m" .json)
    out=$WORK/study-$side-$round-$name
    echo "== round $round, $side: $name (trials 0-1)" >&2
    start=$(date +%s.%N)
    "$dir/cli/xcsf-arm" run "$m" --trials 0,1 --jobs 2 --out "$out" -q >&2
    end=$(date +%s.%N)
    echo "$name $side $round $(awk -v a="$start" -v b="$end" 'BEGIN { print b - a }')" >>"$WORK/figures.txt"
    rm -rf "$out"
  done
}

# One side's test cost per step and learning cost per iteration, from whole trials.
STEP_ROWS=("7dof_cartesian paper7.json cartesian" "7dof_egocentric paper7.json egocentric"
  "3dof_cartesian paper3dof.json cartesian" "10joints_cartesian chain10.json cartesian"
  "14joints_cartesian chain14.json cartesian")
steps_side() {
  local round=$1 side=$2 dir row name arm space tasks config cpu
  dir=$([ "$side" = old ] && echo "$OLD" || echo "$NEW")
  for row in "${STEP_ROWS[@]}"; do
    read -r name arm space <<<"$row"
    config=$WORK/steps-$name.json
    printf '{"arm": "%s", "task_space": "%s", "seed": 5, "iterations": 40000,
 "xcsf": {"max_population": 2000}, "test": {"interval": 20000}}\n' \
      "$ROOT/configs/arms/$arm" "$space" >"$config"
    for tasks in 2000 1; do
      echo "== round $round, $side: test steps, $name, $tasks task(s)" >&2
      cpu=$( { /usr/bin/time -f '%U %S' "$dir/cli/xcsf-arm" trial --config "$config" \
        --test-tasks "$tasks" >"$WORK/trial-$side-$round-$name-$tasks.json"; } 2>&1 | tail -1)
      echo "$name $side $round $tasks $cpu" >>"$WORK/steps.txt"
    done
  done
}

for round in $(seq 1 "$ROUNDS"); do
  if [ $((round % 2)) -eq 1 ]; then sides="old new"; else sides="new old"; fi
  for side in $sides; do
    bench_side "$round" "$side"
    if $STEPS; then steps_side "$round" "$side"; fi
    if $FIGURES; then figures_side "$round" "$side"; fi
  done
done

CPU=$(lscpu | sed -n 's/^Model name: *//p' | head -1)
# (grep finds nothing on a machine without the extension: not an error.)
SIMD=$(grep -o -w -m1 -E 'avx512f' /proc/cpuinfo | head -1 || true)
[ -n "$SIMD" ] || SIMD=$(grep -o -w -m1 -E 'avx2' /proc/cpuinfo | head -1 || true)
mkdir -p "$(dirname "$REPORT")"
/usr/bin/python3 - "$WORK" "$REPORT" "$REV" "$COMMIT" "$(git -C "$ROOT" rev-parse HEAD)" \
  "$CPU" "${SIMD:-baseline}" "$ROUNDS" <<'PY'
import glob, json, os, statistics, sys, time
work, report, rev, old_commit, new_commit, cpu, simd, rounds = sys.argv[1:]
times = {}  # (kind, name) -> side -> [seconds or benchmark real time]
units = {}
for path in glob.glob(os.path.join(work, "bench-*.json")):
    side = os.path.basename(path).split("-")[1]
    if os.path.getsize(path) == 0:
        continue
    with open(path) as f:
        for b in json.load(f)["benchmarks"]:
            if b.get("run_type") != "iteration":
                continue
            times.setdefault(("benchmark", b["name"]), {}).setdefault(side, []).append(b["real_time"])
            units[b["name"]] = b["time_unit"]
figures = os.path.join(work, "figures.txt")
if os.path.exists(figures):
    for line in open(figures):
        name, side, _, seconds = line.split()
        times.setdefault(("figure", name), {}).setdefault(side, []).append(float(seconds))
steps = os.path.join(work, "steps.txt")
if os.path.exists(steps):
    cpu_time = {}  # (name, side, round, tasks) -> CPU seconds
    for line in open(steps):
        name, side, rnd, tasks, user, system = line.split()
        cpu_time[(name, side, rnd, tasks)] = float(user) + float(system)
    for (name, side, rnd, tasks), seconds in sorted(cpu_time.items()):
        if tasks != "2000" or (name, side, rnd, "1") not in cpu_time:
            continue
        with open(os.path.join(work, f"trial-{side}-{rnd}-{name}-2000.json")) as f:
            trial = json.load(f)
        test_steps = sum(t["reached"] * t["mean_steps"] + (t["tasks"] - t["reached"]) * 300
                         for t in trial["tests"])
        tests = seconds - cpu_time[(name, side, rnd, "1")]
        times.setdefault(("step", name), {}).setdefault(side, []).append(1e6 * tests / test_steps)
        units[name] = "us"
        learning = cpu_time[(name, side, rnd, "1")] / trial["iterations"]
        times.setdefault(("learning", name), {}).setdefault(side, []).append(1e6 * learning)
rows = []
for (kind, name), sides in sorted(times.items()):
    if "old" not in sides or "new" not in sides:
        continue
    old, new = statistics.median(sides["old"]), statistics.median(sides["new"])
    rows.append({"kind": kind, "name": name, "unit": units.get(name, "s"), "old": old, "new": new,
                 "ratio": old / new if new > 0 else float("nan"), "old_runs": sides["old"],
                 "new_runs": sides["new"]})
out = {"format": "xcsf-arm release comparison", "old": {"rev": rev, "commit": old_commit},
       "new": {"commit": new_commit}, "cpu": cpu, "simd": simd, "rounds": int(rounds),
       "date": time.strftime("%Y-%m-%dT%H:%M:%S%z"), "load_average": os.getloadavg(), "rows": rows}
tmp = report + ".tmp"
with open(tmp, "w") as f:
    json.dump(out, f, indent=1)
os.replace(tmp, report)
print(f"{rev} ({old_commit[:12]}) against {new_commit[:12]} on {cpu} ({simd}), "
      f"medians of {rounds} alternating rounds; ratio = old / new (above 1: new is faster)")
print(f"{'':8} {'name':<52} {'old':>12} {'new':>12} {'ratio':>7}")
for r in rows:
    print(f"{r['kind']:<8} {r['name']:<52} {r['old']:>10.4g}{r['unit']:>2} "
          f"{r['new']:>10.4g}{r['unit']:>2} {r['ratio']:>7.3f}")
print(f"report: {report}")
PY
