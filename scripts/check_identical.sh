#!/usr/bin/env bash
# Whether this tree's engine computes what another build computes, bit for bit: runs the same
# studies with both binaries and compares every trial file and results.h5 with
# scripts/identical_results.py (the engine version and the wall-clock times aside).
#
#   bash scripts/check_identical.sh OTHER_XCSF_ARM [--fig5b] [--keep DIR]
#
#   OTHER_XCSF_ARM  the other build's cli/xcsf-arm (e.g. from scripts/compare_release.sh's
#                   build/compare/<commit>/build/release/cli/xcsf-arm)
#   --fig5b         also trials 0 and 1 of configs/paper/fig5b.json (500,000 iterations each:
#                   about 2 x 1-2 minutes per binary on 2 cores)
#   --keep DIR      keep the studies in DIR (default: a temporary directory, removed)
#
# The studies: research/performance/identical.json (seed 7: the 2-, 3- and 7-joint arms in both
# task spaces, the controller's damping and limit_aware, joint_lock and joint_gain events,
# learn_from "command", the closest-classifier fallback and the oracle, each with the single
# movement where the arm has the movement's joint) and configs/quickstart.json. This tree's build
# must exist (make build). Exits 0 when every file is identical, 1 otherwise.
set -euo pipefail

usage() { sed -n '2,19p' "$0" | sed 's/^# \{0,1\}//' >&2; exit 2; }
[ $# -ge 1 ] || usage
OTHER=$1; shift
FIG5B=false
KEEP=
while [ $# -gt 0 ]; do
  case $1 in
    --fig5b) FIG5B=true; shift ;;
    --keep) KEEP=${2:?}; shift 2 ;;
    *) usage ;;
  esac
done
ROOT=$(cd "$(dirname "$0")/.." && pwd)
THIS=$ROOT/build/release/cli/xcsf-arm
[ -x "$THIS" ] || { echo "no Release build at $THIS (run: make build)" >&2; exit 1; }
[ -x "$OTHER" ] || { echo "not an executable: $OTHER" >&2; exit 2; }

if [ -n "$KEEP" ]; then
  WORK=$KEEP
  mkdir -p "$WORK"
else
  WORK=$(mktemp -d /tmp/xcsfarm_identical.XXXXXX)
  trap 'rm -rf "$WORK"' EXIT
fi

studies=("research/performance/identical.json" "configs/quickstart.json")
$FIG5B && studies+=("configs/paper/fig5b.json")

status=0
for manifest in "${studies[@]}"; do
  name=$(basename "$manifest" .json)
  trials=()
  [ "$name" = fig5b ] && trials=(--trials 0,1)
  for side in this other; do
    binary=$THIS
    [ $side = other ] && binary=$OTHER
    echo "== $name: $side ($binary)" >&2
    "$binary" run "$ROOT/$manifest" --out "$WORK/$side/$name" --restart --quiet --jobs 2 \
      "${trials[@]}" >/dev/null
  done
  files=0
  while IFS= read -r file; do
    rel=${file#"$WORK/this/$name/"}
    files=$((files + 1))
    if ! /usr/bin/python3 "$ROOT/scripts/identical_results.py" "$file" "$WORK/other/$name/$rel" \
      --ignore-attribute engine_version; then
      echo "DIFFERENT: $name/$rel" >&2
      status=1
    fi
  done < <(find "$WORK/this/$name" -name '*.h5' | sort)
  echo "$name: $files files compared" >&2
done
[ $status = 0 ] && echo "identical: every trial file and results.h5" >&2
exit $status
