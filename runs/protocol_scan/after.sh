#!/usr/bin/env bash
# Runs protocols one after another once the process PID has ended (a lane of scan.sh),
# so that a core freed by one lane goes on with the next protocols:
#   nohup nice bash runs/protocol_scan/after.sh PID NAME [NAME ...] > out/protocol_scan/after.log 2>&1 &
# NAME: a config of workflow/config/protocol_scan/ (friction_0.15_to_300, ...).
set -uo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/../.."
[ $# -ge 2 ] || { echo "usage: after.sh PID NAME [NAME ...]" >&2; exit 2; }
wait_for=$1; shift
for name in "$@"; do
  [ -f "workflow/config/protocol_scan/$name.yaml" ] || { echo "after.sh: no config $name" >&2; exit 2; }
done
while kill -0 "$wait_for" 2>/dev/null; do sleep 60; done
echo "after: process $wait_for ended $(date -u +%FT%TZ)"
for name in "$@"; do
  bash runs/protocol_scan/scan.sh "$name"
done
