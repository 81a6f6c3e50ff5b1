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
dt_mode: cfl
threads: 1
