#!/usr/bin/env bash
# The main job: sets everything up, taps the coupled cell (6000 grains, 10 taps, two
# MPI ranks), and analyses the run.  Output in out/main (override: OUT=dir).
set -euo pipefail
here=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
bash "$here/scripts/setup.sh"
source "$here/scripts/env.sh"
out=${OUT:-$here/out/main}
taps=${TAPS:-10}
ranks=${RANKS:-2}
mkdir -p "$out"
echo "main job: coupled cell, 6000 grains, $taps taps on $ranks ranks -> $out"
start=$(date +%s)
mpirun -np "$ranks" lmp -in "$here/inputs/tap_coupled.in" \
  -var taps "$taps" -var ngrains 6000 -var out "$out" > "$out/screen.txt"
grep "^fix tap:" "$out/screen.txt" || true
echo "main job: DEM took $(( $(date +%s) - start )) s"
tapcell taps "$out/taps.txt" --plot "$out/height.png"
