# The study of Szewc (2010): scenes x methods x particle counts. Edit the sweep here;
# `snakemake --cores 2` reruns exactly the runs a change affects.
results: results            # output folder (runs/, summary.csv, figures/)
sweep:
  scenes: [couette, cavity]
  methods: [wcsph, isph]
  n: [400, 1600, 3600]      # fluid particles, perfect squares
scenes:                     # per-scene end time and output times (the paper's)
  couette:
    t_end: 0.25
    t_out: [0.01, 0.02, 0.05, 0.1, 0.25]
  cavity:
    t_end: 55
    t_out: [5, 10, 15, 20, 25, 30, 35, 40, 45, 50, 55]
dt_mode: paper              # paper: the paper's dt where it gives one, else CFL | cfl
dt: null                    # a fixed dt for every run (overrides dt_mode)
threads: 1                  # numba threads per run; Snakemake runs jobs side by side
poisson_solver: spectral    # ISPH grid solver: spectral (exact, fast) | sor (the paper's)
params:                     # any other sphstudy parameter (sphstudy run --set KEY=VALUE)
  all: {}                   # for every run
  wcsph: {}                 # for WCSPH runs only
  isph: {}                  # for ISPH runs only
resources:                  # per run, for cluster executors (workflow/profiles/slurm)
  runtime_min: 240
  mem_mb: 2000
