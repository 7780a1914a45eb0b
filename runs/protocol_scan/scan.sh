#!/usr/bin/env bash
# The protocol scan's DEM runs (docs/protocol/README.md), in two lanes of one core each,
# each lane a snakemake per protocol in turn.  Resumable: a run carried in
# runs/protocol_scan/NAME/CELL/seedP is unpacked first (unless its folder exists), and
# snakemake skips what is done.  From the repository root:
#   nohup nice bash runs/protocol_scan/scan.sh > out/protocol_scan/scan.log 2>&1 &
#   tapcell stop --config workflow/config/protocol_scan/NAME.yaml    (stops one protocol)
# A lane is a comma-separated list of config names, each with an optional :CORES (the
# snakemake's cores, 1 unless given): bash runs/protocol_scan/scan.sh "a,b" "c:2".
set -uo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/../.."
# The last config of the scan: friction 0.15 to S = 300 in one lane of two cores.  Every
# config is done (the protocols, decks_to_300, decks_stripes and this one): run again, it
# only costs snakemake a minute to find so.
lanes=("friction_0.15_to_300:2")
[ $# -gt 0 ] && lanes=("$@")

run_protocol() {
  local IFS=$' \t\n'   # lane() splits on commas
  local name=${1%%:*} cores=1
  [[ $1 == *:* ]] && cores=${1##*:}
  local config=workflow/config/protocol_scan/$name.yaml
  # the config's out and carry (a protocol taken on to more taps shares its folders)
  local out carry
  out=$(.venv/bin/python -c 'import sys, yaml; print(yaml.safe_load(open(sys.argv[1]))["out"])' "$config") || return 1
  carry=$(.venv/bin/python -c 'import sys, yaml; print(yaml.safe_load(open(sys.argv[1]))["carry"])' "$config") || return 1
  for cell in "$carry"/*/; do
    [ -d "$cell" ] || continue
    cell=$(basename "$cell")
    for run in "$carry/$cell"/seed*/; do
      [ -d "$run" ] || continue
      [ -e "$out/runs/$cell/$(basename "$run")" ] && continue
      tapcell carry unpack --dir "$out/runs/$cell" --carry "$carry/$cell" || return 1
      break
    done
  done
  targets=$(.venv/bin/python - "$config" <<'PY'
import sys, yaml
from tapcell.pipeline.study import validate_config
plan = validate_config(yaml.safe_load(open(sys.argv[1])))
print(" ".join(str(run.path(plan.out) / "stats.json") for run in plan.runs))
PY
)
  echo "scan: $name: $(date -u +%FT%TZ)"
  snakemake $targets --cores "$cores" --rerun-incomplete --configfile "$config"
  echo "scan: $name: snakemake rc $? $(date -u +%FT%TZ)"
}

lane() {
  local IFS=,
  for name in $1; do run_protocol "$name"; done
}

# A snakemake killed with its machine leaves its lock, and the next scan of that protocol
# stops with a LockException.  While no other scan holds out/protocol_scan/.scan.lock
# (the lanes and their runs inherit it), every lock left in this directory is stale.
mkdir -p out/protocol_scan
exec 9>out/protocol_scan/.scan.lock
if flock -n 9; then
  for l in "${lanes[@]}"; do
    for name in ${l//,/ }; do
      name=${name%%:*}
      snakemake --unlock --configfile "workflow/config/protocol_scan/$name.yaml" >/dev/null 2>&1 \
        || echo "scan: $name: could not remove a stale lock" >&2
    done
  done
fi

pids=()
for l in "${lanes[@]}"; do lane "$l" & pids+=($!); done
for p in "${pids[@]}"; do wait "$p"; done
