#!/usr/bin/env bash
# Fig. 8's extents of covered, never-evolved fields against evolved ones, under both rotation
# orders: research/diagnostics' iid_learning with the GA off (theta_ga 1e12: every field is as
# covering made it) and on (theta_ga 200), 100,000 iterations without condensation, N = 2,000,
# by goal babbling and on independent samples, seeds 1-3. Build the diagnostics first
# (research/diagnostics/README.md); then, from the repository root:
#
#   bash research/fields/covering.sh [OUT_DIR]     (default build/covering; about 3 minutes)
#
# Writes one iid_learning report per run to OUT_DIR and prints, per run, both readings of the
# extent (median and first quartile per joint: the bounding box, then twice the stretch).
set -euo pipefail
ROOT=$(cd "$(dirname "$0")/../.." && pwd)
TOOL="$ROOT/build/diagnostics/iid_learning"
OUT=${1:-"$ROOT/build/covering"}
[[ -x "$TOOL" ]] || { echo "covering.sh: build the diagnostics first ($TOOL is missing)" >&2; exit 1; }
mkdir -p "$OUT"
for mode in babble iid; do
  for order in descending ascending; do
    for ga in 200 1e12; do
      config="$OUT/${order}_ga${ga}.json"
      echo "{\"xcsf\": {\"condensation_start\": 1.0, \"rotation_order\": \"$order\", \"theta_ga\": $ga}}" > "$config"
      for seed in 1 2 3; do
        report="$OUT/${mode}_${order}_ga${ga}_s${seed}.txt"
        "$TOOL" "$config" 100000 "$mode" "$seed" > "$report"
        echo "$mode $order theta_ga=$ga seed=$seed"
        grep -E '^(macro|extent median|twice-stretch median)' "$report" | sed 's/^/  /'
      done
    done
  done
done
