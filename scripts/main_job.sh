#!/usr/bin/env bash
# The main job: sets everything up, taps the coupled cell (6000 grains, 10 taps, two
# MPI ranks), and analyses the run: compaction, and the configuration groups of every
# jammed state (classified again in Python, independently of the DEM's compute).
# Output in out/main (override: OUT=dir).
set -euo pipefail
here=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
bash "$here/scripts/setup.sh"
source "$here/scripts/env.sh"
out=${OUT:-$here/out/main}
taps=${TAPS:-10}
ranks=${RANKS:-2}
# A run already there (an earlier main job) is kept: moved aside, never overwritten.
if [ -e "$out/taps.txt" ]; then
  kept="$out.$(date +%Y%m%d-%H%M%S)"
  mv "$out" "$kept"
  echo "main job: the earlier run in $out is kept as $kept"
fi
mkdir -p "$out"
echo "main job: coupled cell, 6000 grains, $taps taps on $ranks ranks -> $out"
start=$(date +%s)
# Everything LIGGGHTS prints goes to screen.txt; the tap lines are shown as they come.
mpirun -np "$ranks" lmp -in "$here/inputs/tap_coupled.in" \
  -var taps "$taps" -var ngrains 6000 -var out "$out" 2>&1 | tee "$out/screen.txt" |
  { grep --line-buffered -E "^(fix tap:|ERROR|WARNING)" || true; }
echo "main job: DEM took $(( $(date +%s) - start )) s"
tapcell taps "$out/taps.txt" --plot "$out/height.png"
# The walls, the diameter and the halves come from the run's cell.txt beside the dump.
tapcell classify "$out/jammed.dump" \
  --plot-state "$out/state.png" --plot-rho "$out/rho.png" | tee "$out/classify.txt"
# Figures and a Markdown summary of the run (paper Fig. 4 per half, SM Figs. S2, S3).
tapcell report "$out" --out "$out/report" --window $(( taps < 5 ? taps : 5 ))
# The jammed states as a movie (frames and MP4), dark front and light rear grains.
tapcell movie "$out" --out "$out/movie"
echo "main job: report in $out/report/report.md"
