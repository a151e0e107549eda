#!/usr/bin/env bash
# The README's main job (`make run`, after the Release build): the quick default study
# configs/quickstart.json (the paper's experiment scaled down: Cartesian and egocentric task spaces,
# 4 trials each, N = 2,000, 40,000 iterations, an offline test of 200 tasks every 2,000, the single
# movement at the end) into results/quickstart/, then its summary table (analysis/summary.py) and
# the paper's figures it has data for (analysis/plot.py) into results/quickstart/plots/.
#
# Every run starts the study over (--restart), so the numbers are always the current build's; an
# interrupted run can be continued with `xcsf-arm resume results/quickstart` and the two analysis
# commands printed at the end. JOBS=N limits the trials run in parallel (default: all cores).
set -euo pipefail
cd "$(dirname "$0")/.."
bin=./build/release/cli/xcsf-arm
manifest=configs/quickstart.json
out=results/quickstart
python=/usr/bin/python3  # Debian's numpy, h5py, matplotlib (the python3 on PATH may lack them)

if [ ! -x "$bin" ]; then
  echo "run_main_job.sh: $bin is missing: build it first (make build)" >&2
  exit 1
fi
if ! "$python" -c 'import h5py, numpy, matplotlib' 2>/dev/null; then
  echo "run_main_job.sh: $python lacks h5py, numpy or matplotlib: run scripts/setup.sh" >&2
  exit 1
fi

start=$SECONDS
echo "== The quick default study ($manifest) =="
"$bin" validate "$manifest"
echo
"$bin" run "$manifest" --out "$out" --restart ${JOBS:+--jobs "$JOBS"}
study_seconds=$((SECONDS - start))

echo
"$python" analysis/summary.py "$out/results.h5"

echo
echo "== Figures (analysis/plot.py) =="
rm -rf "$out/plots"
"$python" analysis/plot.py "$out/results.h5" --out "$PWD/$out/plots"

echo
echo "results: $PWD/$out/results.h5"
echo "plots:   $PWD/$out/plots/"
echo "the study took ${study_seconds} s, the main job $((SECONDS - start)) s"
