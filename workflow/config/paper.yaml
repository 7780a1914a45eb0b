# The paper's full DEM study: 50 realisations, 600 taps, 5 widths and the coupled cell.
# About 450 core-hours at dt = 2e-5 s (docs/benchmarks/README.md, "Cost of a study"); meant for a cluster:
#   snakemake --profile workflow/profiles/slurm --configfile workflow/config/paper.yaml
study: paper
out: out/study_paper
pure: [0.15, 0.2, 0.25, 0.3, 0.35]
coupled: [[0.2, 0.3]]
grains: 6000
taps: 600
windows: [100, 300, 600]
window: 10
seeds: [15485863, 15485867, 15485917, 15485927, 15485933, 15485941, 15485959, 15485989, 15485993, 15486013, 15486041, 15486047, 15486059, 15486071, 15486101, 15486139, 15486157, 15486173, 15486181, 15486193, 15486209, 15486221, 15486227, 15486241, 15486257, 15486259, 15486277, 15486281, 15486283, 15486287, 15486347, 15486421, 15486433, 15486437, 15486451, 15486469, 15486481, 15486487, 15486491, 15486511, 15486517, 15486533, 15486557, 15486571, 15486589, 15486649, 15486671, 15486673, 15486703, 15486707]
ranks: 1
mpi: srun
deck:
  length: 69
  energy: 3
  gravity: 9.81
bootstrap: 200
model: paper
runtime_minutes: 480
