# A quick end-to-end study (small N, short times): same pipeline, own output folder.
results: results/quick
sweep:
  scenes: [couette, cavity]
  methods: [wcsph, isph]
  n: [256, 400]
scenes:
  couette:
    t_end: 0.05
    t_out: [0.01, 0.02, 0.05]
  cavity:
    t_end: 0.5
    t_out: [0.25, 0.5]
  poiseuille:
    t_end: 0.02
    t_out: [0.01, 0.02]
dt_mode: cfl
reference: {cells: 32}
threads: 1
# variants: config.yaml's (paper, isph_shift, viscous_consistent below are those). Snakemake
# merges this file into config.yaml key by key, so a variant given here would only add to or
# change keys of config.yaml's variant of that name, not replace it: give a new name instead.
campaigns:                  # tiny versions of the campaigns, same rules
  stability:
    base: {scene: cavity, n: 256, t_end: 0.3, n_samples: 4}
    grids:
      - {method: wcsph, dt_mode: cfl, dt_factor: [1, 12], c_factor: 10}
      - {method: isph, dt_mode: cfl, dt_factor: [1, 16]}
      - {method: [wcsph, isph], Re: [100, 1000]}
  time_vs_error:
    grids:
      - {scene: cavity, method: [wcsph, isph], n: [256, 400]}
      - {scene: couette, method: [wcsph, isph], n: [256, 400]}
      - {scene: cavity, method: isph, variant: isph_shift, n: [256, 400]}
  variants:
    base: {scene: cavity, n: 400}
    grids:
      - {method: isph, variant: [paper, isph_shift]}
  convergence:
    base: {scene: cavity, method: isph, variant: isph_shift}
    grids:
      - {n: [256, 400]}
  poiseuille:
    base: {scene: poiseuille, method: wcsph}
    grids:
      - {n: [256, 400], variant: [paper, viscous_consistent]}
  gauge:
    base: {scene: cavity, method: isph, n: 256}
    grids:
      - {background_pressure: [0, 1]}
  sound:
    base: {scene: cavity, method: wcsph, n: 256}
    grids:
      - {c_factor: [10, 40], dt_mode: [paper, cfl], t_end: 0.05}
  walls:
    base: {scene: cavity, n: 256}
    grids:
      - {method: [wcsph, isph], wall_reflect: [true, false]}
      - {method: [wcsph, isph], wall_force: [1.0]}
  solvers:
    base: {method: isph}
    grids:
      - {scene: [couette, cavity], n: [256, 400], poisson_solver: [spectral, sor]}
  ensemble:
    base: {scene: cavity, n: 256, jitter: 1.0e-6, seed: [1, 2]}
    grids:
      - {method: isph}
  steady:
    base: {scene: cavity, n: 256, method: isph}
    grids:
      - {Re: [100], t_end: [0.3]}
      - {}
  flow:
    base: {scene: cavity, n: 256, jitter: 1.0e-6, seed: [1]}
    grids:
      - {method: isph}
