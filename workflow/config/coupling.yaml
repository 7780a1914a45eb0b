# The coupling experiment (tapcell experiment) as a study with error bars:
# pure 0.2 and 0.3 and the coupled cell, 6000 grains, 300 taps, windows at 100 and 300.
#   snakemake --cores 2 --configfile workflow/config/coupling.yaml
# 10 realisations: 30 runs of 300 taps at 8.7 s (coupled 11.1 s) per tap at dt = 2e-5 s: about 24 core-hours (docs/benchmarks/README.md, "Cost of a study").
study: coupling
out: out/study_coupling
pure: [0.2, 0.3]
coupled: [[0.2, 0.3]]
grains: 6000
taps: 300
windows: [100, 300]
window: 10
seeds: [15485863, 15485867, 15485917, 15485927, 15485933, 15485941, 15485959, 15485989, 15485993, 15486013]
ranks: 1
mpi: mpirun
deck:
  length: 69
  energy: 3
  gravity: 9.81
bootstrap: 100
model: paper
runtime_minutes: 240
