# Where, if anywhere, assistance pays off: H1 and H2 over user skill, acceptance of
# assistance and planning time, for the DMP method's default and literal forms.
#   lfdassist sweep benchmarks/sensitivity.yaml --out sensitivity
# (docs/study.md, "Sensitivity"; each cell is a whole study with its own report).
study:
  users: 6
  trials: 1
  methods: [dmp, hindsight, direct]
  population: people
  backend: kinematic
  seed: 0
grid:
  dmp.preset: [sound, paper]
  user.speed: [x0.8, x1.0, x1.2]            # skill: the preferred deflection
  user.acceptance: [0.0, 0.05, 0.15]        # m the robot may be off the user's own path
  user.plan_pause: [x0.5, x1.0]             # planning time at each subgoal
