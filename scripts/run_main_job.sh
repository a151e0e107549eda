#!/usr/bin/env bash
# The README's main job. Until the study engine exists (issue 5) it shows the arm, the controller and
# one short XCSF trial: the arm at q = 0; the paper's single movement (section 4.4) controlled by the
# analytic Jacobian in both task spaces, with the centre constraint and a switch to preferring
# q6 = -1.4 at t = 500; then 20,000 iterations of XCSF learning by goal babbling. Later issues make
# it the quick default study.
set -euo pipefail
cd "$(dirname "$0")/.."
bin=./build/release/cli/xcsf-arm

echo "== The paper's 7-DoF arm at q = 0 (fully extended) =="
"$bin" arm --arm configs/arms/paper7.json --q=0,0,0,0,0,0,0

for space in cartesian egocentric; do
  echo
  echo "== Oracle reach in the $space space: q = 0 to [0.25, 0, -0.70] m, q6 = -1.4 from t = 500 =="
  "$bin" reach --task-space "$space" --goal=0.25,0,-0.70 --prefer=q6=-1.4 --switch-at 500 \
    --steps 1000 --noise 0.05
done

echo
echo "== A short XCSF trial: N = 500, 20,000 iterations of goal babbling, offline tests of 200 tasks =="
"$bin" trial --population 500 --iterations 20000 --test-interval 4000 --test-tasks 200 --progress \
  | /usr/bin/env python3 -c 'import json, sys; r = json.load(sys.stdin); print({k: r[k] for k in ("final_reach", "final_path_efficiency", "macro", "micro", "seconds")})'
