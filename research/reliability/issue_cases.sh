#!/usr/bin/env bash
# The cases of a reliability review of the output rule and the value ranges, run against a build:
# each line prints the case, the exit code and the first line of stderr. A study S of 3 tiny trials
# with a tool and a joint lock is made first (a few seconds).
#   bash research/reliability/issue_cases.sh [BINARY]
set -u
B=${1:-./build/release/cli/xcsf-arm}
B=$(readlink -f "$B")
W=$(mktemp -d)
trap 'rm -rf "$W"' EXIT
cd "$W"
cat > M.json <<'JSON'
{"study": "cases", "seed": 2, "trials": 3,
 "base": {"iterations": 2000, "record_interval": 500, "xcsf": {"max_population": 100},
          "test": {"interval": 1000, "tasks": 10},
          "events": [{"at": 1000, "change": {"tool": [0.1, 0, 0]}},
                     {"at": 1000, "change": {"joint_lock": {"joint": "q4", "angle": 1.0}}}]}}
JSON
"$B" run M.json --out S -q >/dev/null 2>&1 || { echo "the study did not run"; exit 1; }
cp S/trials/*/trial-000.h5 T.h5
hash() { find S T.h5 -type f -print0 | sort -z | xargs -0 sha256sum | sha256sum | cut -c1-16; }
case_() {
  local label=$1; shift
  local before after
  before=$(hash)
  "$B" "$@" >out.txt 2>err.txt
  local code=$?
  after=$(hash)
  local kept="files kept"
  [ "$before" = "$after" ] || kept="FILES CHANGED"
  printf '%s\n  exit %s, %s, stdout %s bytes: %s\n' "$label" "$code" "$kept" "$(wc -c <out.txt)" \
    "$(grep -v '^xcsf-arm: invalid input:$' err.txt | head -1 | sed 's/^ *//')"
}
trial_cfg() { printf '{"iterations": 1000, "record_interval": 500, "test": {"interval": 1000, "tasks": 5}, "xcsf": {"max_population": 50}, "events": [{"at": 500, "change": %s}]}' "$1" > ev.json; }
case_ "1. retest S/results.h5 --out S/results.h5" retest S/results.h5 --out S/results.h5
case_ "2. retest S/results.h5 --tasks S/results.h5" retest S/results.h5 --tasks S/results.h5
case_ "3. retest T.h5 --out T.h5" retest T.h5 --out T.h5
case_ "3. retest T.h5 --out S/trials/<e>/trial-001.h5" retest T.h5 --out "$(ls S/trials/*/trial-001.h5)"
case_ "4. merge S --out S/study.json" merge S --out S/study.json
case_ "4. merge S --out S/trials/<e>/trial-000.h5" merge S --out "$(ls S/trials/*/trial-000.h5)"
case_ "5. retest T.h5 --out X --tasks X" retest T.h5 --out X --tasks X
echo '{"iterations": 1000, "record_interval": 500, "test": {"interval": 1000, "tasks": 5}}' > F.json
case_ "5. trial --records F --config F" trial --records F.json --config F.json
for v in '{"tool": [1e154, 0, 0]}' '{"tool": [1e308, 0, 0]}' '{"shoulder_shift": [1e200, 0, 0]}' \
         '{"sensor_offset": [0, 1e300, 0]}' '{"segment_length": {"segment": 0, "scale": 1e200}}' \
         '{"segment_length": {"segment": 1, "length": 1e154}}' \
         '{"joint_limits": {"joint": "q1", "min": -1e308, "max": 1e308}}'; do
  trial_cfg "$v"; case_ "6. trial with the event $v" trial --config ev.json
done
trial_cfg '{"sensor_rotation": {"axis": [1e200, 0, 0], "angle": 0.1}}'
case_ "7. sensor_rotation axis [1e200, 0, 0]" trial --config ev.json
trial_cfg '{"sensor_rotation": {"axis": [1e-320, 0, 0], "angle": 0.1}}'
case_ "7. sensor_rotation axis [1e-320, 0, 0]" trial --config ev.json
trial_cfg '{"sensor_rotation": {"axis": [0, 0, 0], "angle": 0.1}}'
case_ "7. sensor_rotation axis [0, 0, 0]" trial --config ev.json
mkdir -p ro && case_ "8. retest --out onto a path whose parent is a file" retest T.h5 --out F.json/x.h5
case_ "8. retest --tasks /dev/null" retest T.h5 --tasks /dev/null
echo '{"iterations": 1000, "record_interval": 500, "test": {"interval": 1000, "tasks": 5}, "movement": {"enabled": true, "start": [3, 0, 0, 0, 0, 0, 0]}}' > mv.json
case_ "9. a movement start outside the limits" trial --config mv.json
cat > E.json <<'JSON'
{"study": "empty", "trials": 2, "base": {"iterations": 100, "record_interval": 100, "test": {"interval": 100, "tasks": 2}}}
JSON
"$B" slurm E.json --out P >/dev/null 2>&1 && "$B" merge P >/dev/null 2>&1
case_ "9. retest of a study with no trial done" retest P/results.h5
case_ "9. retest of a directory" retest S
mkdir -p cfgdir && case_ "9. trial --config of a directory" trial --config cfgdir
echo '{"iterations": 1500}' > odd.json
case_ "9. trial --config error names the file" trial --config odd.json
echo '{"test": {"interval": 7}}' > it.json
case_ "9. retest --test refusal names its key" retest T.h5 --test it.json
