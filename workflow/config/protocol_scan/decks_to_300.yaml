# Protocol scan (docs/protocol/README.md): the choice confirmed.  The rule chose the
# decks' own protocol at S = 100; this takes the paper study's pure 0.2 and 0.3 runs of
# its first three seeds to S = 300 (R = 3 each), with the paper study's out and carry:
# its runs there go on where they are (pure_0.2 seed 32452843 from its tap 165).
#   nice snakemake --cores 2 --configfile workflow/config/protocol_scan/decks_to_300.yaml \
#       --rerun-incomplete STATS
study: decks_to_300
out: out/paper_study
grains: 6000
window: 10
groups:
  - pure: [0.2, 0.3]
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
carry: runs/paper_study
carry_every: 25
