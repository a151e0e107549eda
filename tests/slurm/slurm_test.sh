#!/usr/bin/env bash
# Integration test of `xcsf-arm slurm` against a real single-node Slurm (scripts/slurm_local.sh):
#   1. a study of 2 experiments x 4 trials as a job array of 4 tasks (2 trials each), submitted
#      with --submit --wait; one array task is cancelled (scancel) while its first trial runs;
#      the merge job runs after the array (afterany) and writes a partial results.h5;
#   2. resubmitting submits only the cancelled task's trials, the interrupted one resumes from its
#      checkpoint, and the merged results.h5 equals, dataset by dataset (h5diff, /timing aside),
#      the one of a local `xcsf-arm run` of the same manifest; a third call submits nothing;
#   3. an array task that hits its time limit (--time 1, one minute) checkpoints on Slurm's
#      SIGTERM, and its trial resumes from the checkpoint on resubmission (then it is cancelled:
#      the trial is far too long to finish).
#   slurm_test.sh XCSF_ARM_BINARY SOURCE_DIR
# Exit 77 (skipped) only where Slurm's packages are not installed or we are not root.
set -euo pipefail
BIN=$(readlink -f "$1")
SRC=$(readlink -f "$2")
for tool in munged slurmctld slurmd sbatch scancel scontrol h5diff; do
  if ! command -v "$tool" >/dev/null; then
    echo "SKIP: $tool is not installed (apt-get install munge slurmctld slurmd slurm-client hdf5-tools; scripts/setup.sh does)"
    exit 77
  fi
done
if [ "$(id -u)" -ne 0 ]; then
  echo "SKIP: a local Slurm needs root (slurmd, munged)"
  exit 77
fi

WORK=$(mktemp -d /tmp/xcsfarm_slurm.XXXXXX)
chmod 0755 "$WORK" # munged runs as user munge and must reach its directory inside
submit_pid=""
cleanup() {
  [ -z "$submit_pid" ] || kill "$submit_pid" 2>/dev/null || true
  bash "$SRC/scripts/slurm_local.sh" stop "$WORK/slurm" || true
  rm -rf "$WORK"
}
trap cleanup EXIT
trap 'exit 130' INT TERM
fail() {
  echo "FAIL: $*" >&2
  for f in "$WORK"/study/slurm/logs/* "$WORK"/limit/slurm/logs/*; do
    [ -f "$f" ] && { echo "--- $f" >&2; tail -n 5 "$f" >&2; }
  done
  exit 1
}
started=$(date +%s)

unset SLURM_CONF
started_slurm=$(bash "$SRC/scripts/slurm_local.sh" start "$WORK/slurm") || fail "the local Slurm did not start"
eval "$started_slurm"
[ "${SLURM_CONF:-}" = "$WORK/slurm/slurm.conf" ] || fail "the local Slurm printed no SLURM_CONF"
cd "$WORK"

json_field() { # FILE PYTHON-EXPRESSION-ON-d
  /usr/bin/python3 -c "import json,sys; d=json.load(open(sys.argv[1])); print($2)" "$1"
}
job_line() { # FILE WHAT: the job id printed after "submitted WHAT job "
  sed -n "s/^submitted $2 job \([0-9]*\).*/\1/p" "$1" | head -n 1
}
wait_for() { # SECONDS DESCRIPTION COMMAND...
  local limit=$1 what=$2
  shift 2
  for _ in $(seq $((limit * 10))); do
    if "$@"; then return 0; fi
    sleep 0.1
  done
  fail "timed out after ${limit} s waiting for $what"
}

# Trials of about 3 s each in Release (300,000 iterations at N = 200), checkpointed at every one of
# their 15 test points, so a cancel lands mid-trial and leaves a checkpoint.
cat >m.json <<'JSON'
{"study": "slurmcheck", "seed": 11, "trials": 4,
 "base": {"iterations": 300000, "record_interval": 5000,
          "test": {"interval": 20000, "tasks": 20}, "xcsf": {"max_population": 200}},
 "experiments": [{"name": "cart", "config": {"task_space": "cartesian"}},
                 {"name": "ego", "config": {"task_space": "egocentric"}}]}
JSON
# One trial far longer than a one-minute time limit, which Slurm enforces within about 30 s after
# it passes (500 million iterations: about 40 minutes in Release at 5 us per iteration).
cat >limit.json <<'JSON'
{"study": "slurmlimit", "seed": 3, "trials": 1,
 "base": {"iterations": 500000000, "record_interval": 1000000,
          "test": {"interval": 10000000, "tasks": 10}, "xcsf": {"max_population": 200}}}
JSON

# ---- 3 (started first, it waits for its time limit in the background) ------------------------
"$BIN" slurm limit.json --out limit --time 1 --submit >limit1.out || fail "slurm limit.json: $(cat limit1.out)"
limit_job=$(job_line limit1.out array)
[ -n "$limit_job" ] || fail "no array job id in: $(cat limit1.out)"

# ---- 1 ----------------------------------------------------------------------------------------
"$BIN" run m.json --out local --jobs 1 --quiet >/dev/null
"$BIN" slurm m.json --out study --trials-per-task 2 --submit --wait >submit1.out 2>&1 &
submit_pid=$!
wait_for 30 "the array job id" grep -q '^submitted array job' submit1.out
array_job=$(job_line submit1.out array)
grep -q "^  'cart 2-3'\$" study/slurm/array-1.sbatch || fail "array-1.sbatch lacks the task 'cart 2-3'"
trial_checkpointed() {
  "$BIN" status study --json >status.json &&
    [ "$(json_field status.json "[t for t in d['trials'] if t['experiment'] == 'cart' and t['trial'] == 2][0]['iteration']")" -gt 0 ]
}
wait_for 300 "cart/trial-002 (array task 1) to checkpoint" trial_checkpointed
scancel "${array_job}_1"
# --wait returns 1: the cancelled task's trials are not done.
rc=0
wait "$submit_pid" || rc=$?
submit_pid=""
[ "$rc" = 1 ] || fail "slurm --submit --wait exited $rc, not 1: $(cat submit1.out)"
grep -q "2 trial(s) are not done" submit1.out || fail "--wait does not name the trials not done: $(cat submit1.out)"
merge_job=$(job_line submit1.out merge)
state=$(scontrol show job "${array_job}_1" | sed -n 's/.*JobState=\([A-Z_]*\).*/\1/p')
[ "$state" = "CANCELLED" ] || fail "array task 1 ended $state, not CANCELLED"
# The merge job started only when every array task had ended.
merge_start=$(scontrol show job "$merge_job" | sed -n 's/.*StartTime=\([0-9T:-]*\).*/\1/p')
last_end=$(scontrol show job "$array_job" | sed -n 's/.*EndTime=\([0-9T:-]*\).*/\1/p' | sort | tail -n 1)
[ -n "$merge_start" ] && [ -n "$last_end" ] || fail "no start/end times from scontrol"
[[ ! "$merge_start" < "$last_end" ]] || fail "the merge job started at $merge_start, before the array ended ($last_end)"
grep -q "results.h5: [0-9] of 8 trial(s); missing:.* cart/trial-002" study/slurm/logs/merge-1_*.out ||
  fail "the merge log does not report a partial results.h5 missing cart/trial-002"
"$BIN" status study --json >status.json
[ "$(json_field status.json "[t for t in d['trials'] if t['experiment'] == 'cart' and t['trial'] == 2][0]['state']")" = interrupted ] ||
  fail "cart/trial-002 is not interrupted after the cancel"

# ---- 2 ----------------------------------------------------------------------------------------
"$BIN" slurm m.json --out study --trials-per-task 2 --submit --wait >submit2.out 2>&1 ||
  fail "resubmission: $(cat submit2.out)"
grep -q "8 trial(s), 6 done, 0 running, 2 to run" submit2.out || fail "resubmission plan: $(cat submit2.out)"
tasks=$(sed -n "s/^  '\(.*\)'\$/\1/p" study/slurm/array-2.sbatch)
[ "$tasks" = "cart 2-3" ] || fail "the resubmitted array runs '$tasks', not only 'cart 2-3'"
grep -q "cart/trial-002: resumed from its checkpoint at iteration [1-9]" study/slurm/logs/array-2_*_0.out ||
  fail "cart/trial-002 did not resume from its checkpoint"
h5diff --exclude-path /timing local/results.h5 study/results.h5 >h5diff.out ||
  fail "results.h5 differs from the local run's: $(head -n 20 h5diff.out)"
grep -q "every trial is done; results.h5 is complete" submit2.out || fail "resubmission: $(cat submit2.out)"
"$BIN" status study | grep -q "totals: 8 done, 0 running, 0 pending, 0 interrupted, 0 failed; results.h5 written" ||
  fail "status after the resubmission"
"$BIN" slurm m.json --out study --submit >submit3.out
grep -q "nothing to submit: every trial is done" submit3.out || fail "third call: $(cat submit3.out)"
[ ! -e study/slurm/array-3.sbatch ] || fail "the third call wrote a script"

# ---- 3 ----------------------------------------------------------------------------------------
limit_done() {
  local s
  s=$(scontrol show job "${limit_job}_0" 2>/dev/null | sed -n 's/.*JobState=\([A-Z_]*\).*/\1/p')
  [ -n "$s" ] && [ "$s" != RUNNING ] && [ "$s" != PENDING ] && [ "$s" != COMPLETING ]
}
wait_for 240 "the time-limited array task to end" limit_done
state=$(scontrol show job "${limit_job}_0" | sed -n 's/.*JobState=\([A-Z_]*\).*/\1/p')
[ "$state" = TIMEOUT ] || fail "the time-limited task ended $state, not TIMEOUT"
grep -q "interrupted by SIGTERM" limit/slurm/logs/array-1_*_0.out || fail "the time-limited run did not stop on SIGTERM"
"$BIN" status limit --json >status.json
[ "$(json_field status.json "d['trials'][0]['state']")" = interrupted ] || fail "the timed-out trial is not interrupted"
at=$(json_field status.json "d['trials'][0]['iteration']")
[ "$at" -gt 0 ] || fail "the timed-out trial left no checkpoint"
"$BIN" slurm limit.json --out limit --submit >limit2.out 2>&1 || fail "limit resubmission: $(cat limit2.out)"
grep -q "0 done, 0 running, 1 to run" limit2.out || fail "limit resubmission plan: $(cat limit2.out)"
resumed() { grep -q "base/trial-000: resumed from its checkpoint at iteration $at" limit/slurm/logs/array-2_*_0.out 2>/dev/null; }
wait_for 120 "the timed-out trial to resume from its checkpoint at iteration $at" resumed
scancel "$(job_line limit2.out array)" "$(job_line limit2.out merge)"

echo "slurm integration test passed in $(($(date +%s) - started)) s (time-limited trial checkpointed at iteration $at)"
