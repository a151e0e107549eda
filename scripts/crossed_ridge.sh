#!/usr/bin/env bash
# The crossed-ridge benchmark of the XCSF literature: f(x, y) = max(exp(-10 (2x-1)^2), exp(-50 (2y-1)^2),
# 1.25 exp(-5 ((2x-1)^2 + (2y-1)^2))) on [0,1]^2; XCSF with N = 6,400, eps0 = 0.01, theta_GA = 50,
# condensation from 90 %, 100,000 iterations; test MAE on 10,000 fresh points.
#
#   bash scripts/crossed_ridge.sh [SEEDS] [CLOSEST]    (defaults 10: seeds 1..10; 10)
#
# CLOSEST is condensation_closest, the micro-classifiers of the closest-classifier set that
# condensation matches by (research/learners.md, "Crossed ridge", has the sweep that chose 10).
# Prints one line per seed (test MAE, macro-classifiers, seconds), their medians and the worst. The data are
# drawn by numpy under /usr/bin/python3 (the python3 first on PATH may lack numpy), seeded, so every
# run sees the same training and test sets. Needs a Release build (make build).
set -euo pipefail

SEEDS=${1:-10}
CLOSEST=${2:-10}
ROOT=$(cd "$(dirname "$0")/.." && pwd)
BIN="$ROOT/build/release/cli/xcsf-arm"
WORK=$(mktemp -d /tmp/xcsfarm_ridge.XXXXXX)
trap 'rm -rf "$WORK"' EXIT
[[ -x "$BIN" ]] || { echo "no Release build at $BIN (run: make build)" >&2; exit 1; }

/usr/bin/python3 - "$WORK" <<'PY'
import sys
import numpy as np

def ridge(x, y):
    a, b = 2 * x - 1, 2 * y - 1
    return np.maximum.reduce([np.exp(-10 * a**2), np.exp(-50 * b**2), 1.25 * np.exp(-5 * (a**2 + b**2))])

rng = np.random.default_rng(2012)
for name, n in (("train", 100_000), ("test", 10_000)):
    x = rng.uniform(size=(n, 2))
    np.savetxt(f"{sys.argv[1]}/{name}.csv", np.column_stack([x, ridge(x[:, 0], x[:, 1])]),
               delimiter=",", header="x1,x2,y1", comments="", fmt="%.17g")
PY
echo '{"max_population": 6400, "eps0": 0.01, "theta_ga": 50, "condensation_start": 0.9, "mu": 0.2,' \
  '"condensation_closest": '"$CLOSEST"'}' >"$WORK/ridge.json"

for ((s = 1; s <= SEEDS; ++s)); do
  "$BIN" fit --train "$WORK/train.csv" --test "$WORK/test.csv" --config "$WORK/ridge.json" \
    --iterations 100000 --seed "$s" >"$WORK/out$s.json"
done
/usr/bin/python3 - "$WORK" "$SEEDS" <<'PY'
import json, sys, statistics
rows = [json.load(open(f"{sys.argv[1]}/out{s}.json")) for s in range(1, int(sys.argv[2]) + 1)]
for s, r in enumerate(rows, 1):
    print(f"seed {s}: test MAE {r['test_mae']:.5f}, macro {r['macro']}, {r['seconds']:.2f} s")
med = lambda k: statistics.median(r[k] for r in rows)
print(f"median: test MAE {med('test_mae'):.5f} (target <= 0.004), macro {med('macro')} "
      f"(target <= 1300), {med('seconds'):.2f} s (target <= 2.7 s)")
worst = max(rows, key=lambda r: r["test_mae"])
print(f"worst seed: test MAE {worst['test_mae']:.5f}, largest macro {max(r['macro'] for r in rows)}")
PY
