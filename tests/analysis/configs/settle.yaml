# One sphere settling in a closed box of viscous liquid (tests/analysis/test_diagnose.cpp,
# docs/diagnosis.md): walls on all six faces, no inflow. A glass-like sphere (d = 10 mm,
# 2650 kg/m^3) in a glycerol-water mix (1000 kg/m^3, 0.5 Pa s): Stokes relaxation time
# rho_s d^2 / (18 mu) = 0.03 s, terminal speed about 0.14 m/s at Re about 3, so the 0.3 s of
# the one flow step hold the acceleration and the fall at terminal speed; the sphere does not
# reach the floor (no contact). Its time series is the measured record, sampled every 2.5 ms
# (a 400 frames/s camera): twelve samples per relaxation time resolve the acceleration, which
# tells inertia (density, added mass) from drag; at terminal speed only their ratio shows.
run:
  name: settle
  progress_interval: 0
grid:
  origin: [0.0, 0.0, 0.0]
  spacing: [0.02, 0.02, 0.02]
  counts: [3, 3, 8]
fluid:
  density: 1000
  viscosity: 0.5
gravity: [0, 0, -9.81]
flow:
  steps:
    - {velocity: 0.0, duration: 0.3}   # no inflow: the box is closed
  settle_duration: 0.001               # the run's record ends with a settle snapshot
coupling:
  preflow: {enabled: false}
  one_way: {enabled: false}
  # A fixed coupling step of 1/12 of the sphere's relaxation time (the default rule, 1/200,
  # would need 2000 steps): explicit coupling is accurate to a few per cent at this ratio, the
  # synthetic data come from the same model, and the samples stay at the same times when a
  # candidate changes the relaxation time (stone density). The rule is relaxed to 0.15 so that
  # densities down to 0.6 x 2650 kg/m^3 pass.
  interval: 0.0025
  max_relaxation_ratio: 0.15
  heartbeat_timeout: 10
  startup_timeout: 20
  forces: {interpolation: trilinear}   # matches the default porosity method 'exact'
dem:
  scenario: particles
  contact:
    stone: {kn: 1.0e4, ks: 1.0e4, mu: 0.5}
    wall: {kn: 1.0e4, ks: 1.0e4, mu: 0.5}
  particles:
    - {position: [0.03, 0.03, 0.14], radius: 0.005, density: 2650}
  walls:
    planes:
      - {point: [0, 0, 0], normal: [0, 0, 1]}
      - {point: [0, 0, 0.16], normal: [0, 0, -1]}
      - {point: [0, 0, 0], normal: [1, 0, 0]}
      - {point: [0.06, 0, 0], normal: [-1, 0, 0]}
      - {point: [0, 0, 0], normal: [0, 1, 0]}
      - {point: [0, 0.06, 0], normal: [0, -1, 0]}
cfd:
  solver: {pressure: pcg-ic}   # the multigrid does not pay on 72 cells
output:
  interval: 0.0025
  fields: false   # the tracks need the particles only
