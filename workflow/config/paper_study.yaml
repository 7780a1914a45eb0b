# The paper's DEM study with real statistics (five widths, several realisations, S up
# to 600), in three run groups of 6000 grains with the decks' defaults:
#   1. pure cells delta = 0.15 .. 0.35 to S = 100, 4 realisations;
#   2. pure 0.2, pure 0.3 and the coupled cell 0.2 | 0.3 to S = 600, 3 realisations,
#      windows at 100, 300, 600 (their S = 100 runs are the first three of group 1);
#   3. the paper's experimental cell 0.25 | 0.35 with its pure cells to S = 300,
#      3 realisations, windows at 100 and 300 (the pure runs are those of group 1).
# 26 DEM runs: 6 200 pure taps and 2 700 coupled taps.  Cost at the decks' dt = 2e-5 s
# (docs/benchmarks/bench_tap_measured_dt.txt: 1.44 core-s per tap per 1000 grains on 1
# rank, 8.6 s per tap of 6003 grains; the coupled cell 1.28 times that): 6 200 x 8.6 s +
# 2 700 x 11.1 s = 83 000 core-s, about 23 core-hours, 12 h on 2 cores.  Measured in the
# study itself (2-core x86 VM, two 1-rank runs side by side and nothing else): 14.4 s
# per pure tap and 18.4 s per coupled tap of each run, so 6 200 x 14.4 s + 2 700 x 18.4 s
# = 139 000 core-s, about 39 core-hours, 19 h of the two cores (two runs on two cores run
# slower each than one run alone: the benchmark's 8.6 s is a lone run's).
#   snakemake --cores 2 --configfile workflow/config/paper_study.yaml
study: paper_study
out: out/paper_study
grains: 6000
window: 10
groups:
  - pure: [0.15, 0.2, 0.25, 0.3, 0.35]
    taps: 100
    windows: [100]
    seeds: [15485863, 32452843, 49979687, 86028121]
  - pure: [0.2, 0.3]
    coupled: [[0.2, 0.3]]
    taps: 600
    windows: [100, 300, 600]
    seeds: [15485863, 32452843, 49979687]
  - pure: [0.25, 0.35]
    coupled: [[0.25, 0.35]]
    taps: 300
    windows: [100, 300]
    seeds: [15485863, 32452843, 49979687]
ranks: 1
mpi: mpirun
deck:
  length: 69
  energy: 3
  gravity: 9.81
bootstrap: 200
model: paper
runtime_minutes: 180
# Every run is packed into runs/paper_study/CELL/seedP every 25 taps (tapcell dem
# --carry-every, docs/manual.md): a machine that ends without warning loses at most the
# taps since a run's last part; commit runs/paper_study to keep them.
carry: runs/paper_study
carry_every: 25
