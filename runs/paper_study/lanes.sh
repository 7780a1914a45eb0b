#!/usr/bin/env bash
# Run study runs one after the other in one lane, each to the taps asked for (a run
# resumes from its restart file; `tapcell dem` with more taps than it has carries it on).
# Start one lane per core, from the repository root, for example
#   nohup runs/paper_study/lanes.sh pure_0.2:32452843:300 pure_0.3:49979687:300 > lane1.log 2>&1 &
# The settings are workflow/config/paper_study.yaml's (6000 grains, length 69, energy 3,
# gravity 9.81, 1 rank); the status goes to out/paper_study/lanes/, not to the run
# folder, so that snakemake later carries a run on to the config's 600 taps.
set -uo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/../.."
if [ $# -eq 0 ]; then
  echo "usage: $0 CELL:SEED:TAPS ..." >&2
  exit 2
fi
export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1
mkdir -p out/paper_study/lanes
for job in "$@"; do
  IFS=: read -r cell seed taps <<< "$job"
  if [ -z "$cell" ] || [ -z "$seed" ] || [ -z "$taps" ]; then
    echo "$0: '$job' is not CELL:SEED:TAPS" >&2
    exit 2
  fi
  echo "$(date +%T) $cell seed $seed to $taps taps"
  nice tapcell dem --cell "$cell" --seed "$seed" --dir "out/paper_study/runs/$cell/seed$seed" \
      --taps "$taps" --grains 6000 --ranks 1 --var length 69 --var energy 3 --var gravity 9.81 \
      --status "out/paper_study/lanes/$cell.$seed.json" \
      > "out/paper_study/lanes/$cell.$seed.log" 2>&1
  code=$?
  echo "$(date +%T) $cell seed $seed: exit $code (out/paper_study/lanes/$cell.$seed.log)"
  [ $code -eq 0 ] || exit $code
done
