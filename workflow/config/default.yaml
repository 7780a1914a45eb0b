# The small default study: finishes in a few minutes on 2 cores.
study: small
out: out/study_small          # runs, aggregate, predictions, report
pure: [0.2, 0.3]              # pure cells, delta
coupled: [[0.2, 0.3]]         # coupled cells [delta1 (middle), delta2 (outer)]
grains: 276                   # per cell, rounded to whole rows of `length` grains
taps: 4                       # taps S per run
windows: [4]                  # window ends (taps window-1..S averaged)
window: 2
seeds: [15485863, 15485867]   # one realisation each; primes > 10000
ranks: 1                      # MPI ranks per DEM run
mpi: mpirun                   # srun on Slurm
deck:                         # further deck variables (inputs/tap_*.in)
  length: 23
  energy: 3
  gravity: 9.81
bootstrap: 20                 # resamples over realisations for X and predictions
model: paper
runtime_minutes: 30           # per DEM run, for the cluster's scheduler
