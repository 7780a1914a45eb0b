# Protocol scan (docs/protocol/README.md): the paper's other filling (its method ii,
# ordered stripes: fill stripes) at the chosen protocol, the decks', one realisation per
# width to S = 100: does it approach the random filling's rho_a from the other side?
#   nice snakemake --cores 2 --configfile workflow/config/protocol_scan/decks_stripes.yaml \
#       --rerun-incomplete STATS
study: decks_stripes
out: out/protocol_scan/decks_stripes
grains: 6000
window: 10
groups:
  - pure: [0.2, 0.3]
    taps: 100
    windows: [50, 100]
    seeds: [15485863]
ranks: 1
mpi: mpirun
deck:
  length: 69
  energy: 3
  gravity: 9.81
  fill: stripes
bootstrap: 20
model: paper
runtime_minutes: 180
carry: runs/protocol_scan/decks_stripes
# a tap of this filling takes about 12 times one of the random filling (the crystal
# rings for up to max_time): carried every 5 taps, not 25
carry_every: 5
