#!/usr/bin/env bash
# The README's main job. For now (issue 2) it demonstrates the arm and its controller: the paper's
# single movement (section 4.4) controlled by the analytic Jacobian, with the centre constraint and a
# switch to preferring q6 = -1.4 at t = 500. Later issues make it the quick default study.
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
