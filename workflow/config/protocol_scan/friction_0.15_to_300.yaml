# Protocol scan (docs/protocol/README.md), the lead taken on: friction 0.15 at full size,
# delta 0.2 and 0.3, the paper study's first three seeds, to S = 300 (windows 50, 100,
# 300), so that the rule can use the paper's S = 300 triples, where the decks' delta 0.3
# falls short (0.594 against 0.628).  The same out and carry as friction_0.15.yaml: its
# runs to S = 100 go on from where they are.
#   nice snakemake --cores 2 --configfile workflow/config/protocol_scan/friction_0.15_to_300.yaml \
#       --rerun-incomplete STATS
study: protocol_friction_0.15_to_300
out: out/protocol_scan/friction_0.15
grains: 6000
window: 10
groups:
  - pure: [0.2, 0.3]
    taps: 300
    windows: [50, 100, 300]
    seeds: [15485863, 32452843, 49979687]
ranks: 1
mpi: mpirun
deck:
  length: 69
  energy: 3
  gravity: 9.81
  friction: 0.15
bootstrap: 20
model: paper
runtime_minutes: 180
carry: runs/protocol_scan/friction_0.15
carry_every: 25
