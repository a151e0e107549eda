#!/usr/bin/env bash
# ctest driver: runs a tiny study (4 experiments x 3 trials: body changes, the stale oracle, the
# single movement) with the real binary, checks its results.h5 with h5py (check_results.py under
# /usr/bin/python3, whose numpy and h5py come from apt), then a partial study's merged results.h5
# the same way.
#   run_check.sh XCSF_ARM_BINARY
set -euo pipefail
BIN=$1
HERE=$(cd "$(dirname "$0")" && pwd)
WORK=$(mktemp -d /tmp/xcsfarm_pycheck.XXXXXX)
trap 'rm -rf "$WORK"' EXIT
if ! /usr/bin/python3 -c 'import h5py, numpy' 2>/dev/null; then
  echo "SKIP: /usr/bin/python3 lacks h5py or numpy (apt-get install python3-h5py python3-numpy)"
  exit 77
fi
cat >"$WORK/tiny.json" <<'JSON'
{"study": "pycheck", "seed": 2, "trials": 3,
 "base": {"iterations": 3000, "record_interval": 500, "test": {"interval": 1000, "tasks": 10},
          "xcsf": {"max_population": 100}},
 "experiments": [{"name": "plain"},
                 {"name": "changed", "config": {"test": {"interval": 200, "after_event_interval": 100, "after_event_span": 400},
                  "events": [{"at": 1200, "change": {"tool": [0.1, 0, 0]}},
                             {"at": 2200, "change": {"joint_lock": {"joint": "q4", "angle": 1.0}}}]}},
                 {"name": "stale", "config": {"learner": "stale_oracle", "test": {"interval": 200},
                  "events": [{"at": 1200, "change": {"joint_lock": {"joint": "q4", "angle": 1.0}}}]}},
                 {"name": "moving", "config": {"movement": {"enabled": true, "steps": 60, "switch_at": 30}}}]}
JSON
"$BIN" run "$WORK/tiny.json" --out "$WORK/full" --jobs 2 --quiet
/usr/bin/python3 "$HERE/check_results.py" "$WORK/full/results.h5" --trials 3
"$BIN" run "$WORK/tiny.json" --out "$WORK/partial" --trials 0,2 --quiet
"$BIN" merge "$WORK/partial"
/usr/bin/python3 "$HERE/check_results.py" "$WORK/partial/results.h5" --trials 3
