# The 20-cell sweep of docs/sweep.md and docs/benchmarks.md: the DMP method's p_max against
# the user population, small kinematic studies (2 users x 2 trials x 2 methods = 8 trials
# per cell, 160 in all).
study:
  users: 2
  trials: 2
  methods: [dmp, direct]
  backend: kinematic
  max_time: 60
grid:
  dmp.p_max: [0.7, 0.8, 0.9, 0.95, 0.99]
  population: [demo-like, direct, axis, novice]
