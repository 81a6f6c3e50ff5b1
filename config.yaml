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
  poiseuille:               # not in the paper (the campaign `poiseuille` runs it)
    t_end: 0.5
    t_out: [0.02, 0.05, 0.1, 0.25, 0.5]
dt_mode: paper              # paper: the paper's dt where it gives one, else CFL | cfl
dt: null                    # a fixed dt for every run (overrides dt_mode)
threads: 1                  # numba threads per run; Snakemake runs jobs side by side
reference: {cells: 256}     # the cavity's finite-difference reference: grid cells per side
poisson_solver: spectral    # ISPH grid solver: spectral (exact, fast) | sor (the paper's)
params:                     # any other sphstudy parameter (sphstudy run --set KEY=VALUE)
  all: {}                   # for every run (a key of one method: for its runs only)
  wcsph: {}                 # for WCSPH runs only
  isph: {}                  # for ISPH runs only
variants:                   # named option sets beyond paper mode ({} = paper mode); every
  paper: {}                 # improvement uses the consistent viscous operator (Couette bounds)
  wcsph_cfl: {dt_mode: cfl, viscous: morris, viscous_normalise: true}
  wcsph_delta: {dt_mode: cfl, delta: 0.1, viscous: morris, viscous_normalise: true}
  wcsph_shift: {dt_mode: cfl, shifting: 2, density: summation, viscous: morris, viscous_normalise: true}
  isph_grid_div: {isph_divergence: grid}   # paper mode with the grid's face divergence
  isph_dc: {density_correction: 0.02}      # paper mode + the density source the paper's outlook names
  viscous_consistent: {viscous: morris, viscous_normalise: true}   # paper mode + the consistent operator
  isph_grid: {isph_gradient: grid, isph_divergence: grid}   # a baseline: the exact grid projection
  isph_bg: {background_pressure: 1.0, viscous: morris, viscous_normalise: true}
  isph_shift: {isph_gradient: grid, shifting: 2, viscous: morris, viscous_normalise: true}
  isph_shift_dc: {isph_gradient: grid, shifting: 2, density_correction: 0.05, viscous: morris, viscous_normalise: true}
  isph_best: {isph_gradient: grid, shifting: 2, h_factor: 1.5, viscous: morris, viscous_normalise: true}
  isph_best_hgrow: {isph_gradient: grid, shifting: 2, viscous: morris, viscous_normalise: true}   # h / dx by the campaign
  delta_plus: {dt_mode: cfl, delta: 0.1, shifting: 2, viscous: morris, viscous_normalise: true}   # delta+-SPH (docs/schemes.md)
  edac_tvf: {edac_tvf: true}  # EDAC's transport-velocity form (docs/schemes.md)
  iisph_shift: {shifting: 2}   # IISPH with particle shifting (docs/schemes.md)
campaigns:                  # studies beyond the paper; list values are swept (one run each)
  stability:                # `snakemake --cores 2 stability`
    base: {scene: cavity, n: 1600, t_end: 10, n_samples: 50}   # samples every 0.2 > dt
    grids:
      - {method: wcsph, dt_mode: cfl, integrator: [kdk], dt_factor: [0.5, 1, 1.5, 2, 3, 4, 6, 8], c_factor: [5, 10, 20, 40]}
      - {method: wcsph, dt_mode: cfl, integrator: [ab3], dt_factor: [0.5, 1, 1.5, 2, 3, 4], c_factor: [10]}
      - {method: isph, dt_mode: cfl, dt_factor: [0.5, 1, 2, 4, 8]}
      - {method: [wcsph, isph], Re: [100, 400, 1000, 3200, 5000]}
  time_vs_error:            # `snakemake --cores 2 time_vs_error` (left out for cost on 2 cores:
    grids:                  # N = 14400, and the 1.7e6-step paper-dt WCSPH at N = 900 and 6400)
      - {scene: cavity, method: wcsph, dt_mode: [cfl], n: [400, 900, 1600, 3600]}
      - {scene: cavity, method: isph, dt_mode: [paper, cfl], n: [400, 900, 1600, 3600, 6400]}
      - {scene: cavity, method: wcsph, dt_mode: [paper], n: [400, 1600, 3600]}
      - {scene: couette, method: [wcsph, isph], n: [400, 900, 1600, 3600, 6400]}
      # and the most accurate option set of each method (variants:)
      - {scene: cavity, method: isph, variant: isph_best, dt_mode: [paper, cfl], n: [400, 900, 1600, 3600, 6400]}
      - {scene: cavity, method: wcsph, variant: wcsph_shift, n: [400, 900, 1600, 3600]}
      # the schemes beyond the paper (docs/schemes.md), each in its default form
      - {scene: [cavity, couette], method: [edac, isph_pps, iisph, tvf], n: [400, 900, 1600, 3600]}
      - {scene: [cavity, couette], method: edac, variant: edac_tvf, n: [400, 900, 1600, 3600]}
      - {scene: [cavity, couette], method: wcsph, variant: delta_plus, n: [400, 900, 1600, 3600]}
      - {scene: [cavity, couette], method: iisph, variant: iisph_shift, n: [400, 900, 1600, 3600]}
  variants:                 # `snakemake --cores 2 variants`: cavity N = 3600 at t = 55, and
    grids:                  # each variant's Couette and Re = 100 checks
      - {scene: cavity, n: 3600, method: wcsph, variant: [paper, wcsph_cfl, wcsph_delta, wcsph_shift]}
      - {scene: cavity, n: 3600, method: isph, variant: [paper, isph_grid_div, isph_dc, isph_grid, isph_bg, isph_shift, isph_shift_dc, isph_best]}
      - {scene: cavity, n: 1600, method: isph, variant: [isph_grid_div, isph_dc, isph_grid, isph_bg]}
      - {scene: couette, n: [1600, 3600], method: wcsph, variant: [wcsph_cfl, wcsph_delta, wcsph_shift]}
      - {scene: couette, n: [1600, 3600], method: isph, variant: [isph_bg, isph_shift, isph_shift_dc, isph_best]}
      - {scene: cavity, n: 1600, Re: [100], t_end: [10], method: wcsph, variant: [wcsph_cfl, wcsph_delta, wcsph_shift]}
      - {scene: cavity, n: 1600, Re: [100], t_end: [10], method: isph, variant: [isph_grid_div, isph_dc, isph_grid, isph_bg, isph_shift, isph_shift_dc, isph_best]}
  convergence:              # `snakemake --cores 2 convergence`
    base: {scene: cavity, method: isph, variant: isph_best}
    grids:
      - {n: [1600, 3600, 6400, 14400]}
      - {method: wcsph, variant: wcsph_shift, n: [1600, 3600, 6400]}   # 14400: ~40 CPU min
      # isph_best with h / dx growing as N^(1/4) (h ~ dx^(1/2), after Quinlan et al. 2006)
      # from its 1.5 at N = 1600 (which is isph_best's run)
      - {variant: isph_best_hgrow, n: [3600], h_factor: [1.84]}
      - {variant: isph_best_hgrow, n: [6400], h_factor: [2.12]}
      # N = 14400 at h / dx = 2.6: left out (~15 CPU min, and the series is worse at every N)
  poiseuille:               # `snakemake --cores 2 poiseuille`: the body-force channel, whose
    base: {scene: poiseuille}   # steady state depends on nu: the paper's viscous operator
    grids:                  # against the consistent one, error against dx
      - {method: [wcsph, isph], n: [400, 1600, 3600, 6400], variant: [paper, viscous_consistent]}
  gauge:                    # `snakemake --cores 2 gauge`: the pressure level of (3.12), which
    base: {scene: cavity, method: isph}   # the paper leaves open (paper mode: min p = 0);
    grids:                  # p_b = 0 is the study's run
      - {n: [1600, 3600], background_pressure: [0, 0.03, 0.1, 0.3, 1]}
  hdx:                      # `snakemake --cores 2 hdx`: h / dx, which the paper does not state
    base: {n: 1600}         # (h = 2 dx, the study's, reuses its runs)
    grids:
      - {scene: [couette, cavity], method: [wcsph, isph], h_factor: [1.3, 1.5, 2.0, 2.5]}
  sound:                    # `snakemake --cores 2 sound`: WCSPH c / U at the paper's dt and at
    base: {scene: cavity, method: wcsph}   # each c's own CFL step (c = 10 reuses the study's)
    grids:
      - {n: 1600, c_factor: [10, 20, 40, 80, 160], dt_mode: [paper, cfl]}
      - {n: 3600, c_factor: [10, 20, 40, 80], dt_mode: [cfl]}   # paper dt: 28 CPU min per c
  walls:                    # `snakemake --cores 2 walls`: the wall safety net (guard.reflect)
    base: {scene: cavity}   # on (the study's runs) and off, and Monaghan's wall force
    grids:
      - {method: [wcsph, isph], n: [1600, 3600], wall_reflect: [true, false]}
      - {method: [wcsph, isph], n: [1600, 3600], wall_force: [1.0]}
  solvers:                  # `snakemake --cores 2 solvers`: ISPH on the paper's SOR beside the
    base: {method: isph}    # spectral solve; Figs. 6 and 11 draw both
    grids:
      - {scene: [couette, cavity], n: [400, 1600, 3600], poisson_solver: [spectral, sor]}
  ensemble:                 # `snakemake --cores 2 ensemble`: K = 5 realisations of each
    base: {scene: cavity, jitter: 1.0e-6, seed: [1, 2, 3, 4, 5]}   # configuration, the
    grids:                  # lattice perturbed by up to 1e-6 dx (seeded)
      - {method: isph, n: [400, 1600, 3600]}
      - {method: wcsph, n: [400, 1600, 3600]}     # the paper's dt: 5 x 5 and 5 x 11 CPU min
      - {method: isph, variant: isph_best, n: [3600]}
      - {method: wcsph, variant: wcsph_shift, n: [3600]}
  steady:                   # `snakemake --cores 2 steady`: the cavity at Re = 100, 400 and
    base: {scene: cavity, n: 1600}   # 1000 near its steady state, against Ghia's columns
    grids:
      - {method: [wcsph, isph], Re: [100], t_end: [20]}
      - {method: [wcsph, isph], Re: [400], t_end: [40]}
      - {method: [wcsph, isph], Re: [1000], t_end: [55]}
      - {method: isph, variant: isph_best, Re: [100], t_end: [20]}
      - {method: isph, variant: isph_best, Re: [400], t_end: [40]}
      - {method: isph, variant: isph_best, Re: [1000], t_end: [55]}
      - {method: wcsph, variant: wcsph_shift, Re: [100], t_end: [20]}
      - {method: wcsph, variant: wcsph_shift, Re: [400], t_end: [40]}
      - {method: wcsph, variant: wcsph_shift, Re: [1000], t_end: [55]}
  flow:                     # `snakemake --cores 2 flow`: the fields of the cavity at N = 3600,
    base: {scene: cavity, n: 3600, jitter: 1.0e-6, seed: [1]}   # paper mode and the best
    grids:                  # option sets (the ensemble's first realisations, reused)
      - {method: [wcsph, isph]}
      - {method: isph, variant: isph_best}
      - {method: wcsph, variant: wcsph_shift}
resources:                  # per run, for cluster executors (workflow/profiles/slurm)
  runtime_min: 240
  mem_mb: 2000
