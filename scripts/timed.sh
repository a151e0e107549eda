#!/usr/bin/env bash
# Runs one stage of `make test` and records its wall time, so that the last lines of a CI log say
# where the time went:
#
#   bash scripts/timed.sh NAME COMMAND...   run COMMAND, append "NAME: S s" to build/stage-times.txt
#   bash scripts/timed.sh --report          print build/stage-times.txt and the total
#   bash scripts/timed.sh --reset           start a new record
#
# The command's exit status is passed through.
set -uo pipefail
ROOT=$(cd "$(dirname "$0")/.." && pwd)
RECORD=$ROOT/build/stage-times.txt
case ${1:-} in
  --reset) mkdir -p "$ROOT/build"; : > "$RECORD"; exit 0 ;;
  --report)
    [ -f "$RECORD" ] || exit 0
    echo "make test stages (wall seconds, $(nproc) cores):"
    awk '{print "  " $0; s += $2} END {print "  total: " s " s"}' "$RECORD"
    exit 0 ;;
  "") sed -n '2,9p' "$0" | sed 's/^# \{0,1\}//' >&2; exit 2 ;;
esac
NAME=$1; shift
mkdir -p "$ROOT/build"
START=$(date +%s)
"$@"
STATUS=$?
echo "$NAME: $(( $(date +%s) - START )) s$([ $STATUS -ne 0 ] && echo " (failed, exit $STATUS)")" >> "$RECORD"
exit $STATUS
