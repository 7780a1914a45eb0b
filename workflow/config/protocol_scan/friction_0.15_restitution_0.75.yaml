# Protocol scan (docs/protocol/README.md): the decks at energy 3, gravity 9.81, restitution 0.75
# and friction 0.15 (the pair the single protocols point to: friction 0.15 orders delta 0.3
# more, restitution 0.75 delta 0.2), at full size (6000 grains rounded to 87 rows of 69:
# 6003), delta 0.2 and 0.3, the paper study's first two seeds (the same fillings), to
# S = 100 with windows at 50 and 100.
#   nice snakemake --cores 2 --configfile workflow/config/protocol_scan/friction_0.15_restitution_0.75.yaml \
#       --rerun-incomplete STATS
# (STATS: the runs' stats.json; runs/protocol_scan/README.md gives the whole command)
study: protocol_friction_0.15_restitution_0.75
out: out/protocol_scan/friction_0.15_restitution_0.75
grains: 6000
window: 10
groups:
  - pure: [0.2, 0.3]
    taps: 100
    windows: [50, 100]
    seeds: [15485863, 32452843]
ranks: 1
mpi: mpirun
deck:
  length: 69
  energy: 3
  gravity: 9.81
  restitution: 0.75
  friction: 0.15
bootstrap: 20
model: paper
runtime_minutes: 180
carry: runs/protocol_scan/friction_0.15_restitution_0.75
carry_every: 25
