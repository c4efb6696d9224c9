# Stone displacements in a tiny channel, for the diagnosis tests on displacement records
# (tests/analysis/test_diagnose.cpp, docs/diagnosis.md): four spheres standing in for stones
# (d = 2.5-4 cm, 2650 kg/m^3), each in its own lane so that they never touch, on the floor of a
# channel 0.4 m x 0.2 m x 0.15 m deep (cells of 5 cm, mixing-length closure), with PFC rolling
# resistance mu_roll = 0.05 standing in for the stones' angularity (a sphere without it rolls at
# any flow). Three flow steps of 0.4 s (0.3, 0.45, 0.6 m/s), each followed by 0.1 s without flow:
# the spheres roll 1-1.5 cm in the first, 3-5 cm in the second, 9-12 cm in the third and stop
# before the end plate at x = 0.39 m. The measured records are those of a flume campaign: the
# displaced-stone counts per step (thresholds 0.25, 0.5, 1 Dn50) and the laser scans of the bed
# after each step as height-difference grids (1 cm, whole bed; synth --scan-region 0,0,0.4,0.2
# --height-noise 0.002).
run:
  name: displace
  progress_interval: 0
grid:
  origin: [0.0, 0.0, 0.0]
  spacing: [0.05, 0.05, 0.05]
  counts: [8, 4, 3]
fluid:
  density: 1000
  viscosity: 1.0e-3
gravity: [0, 0, -9.81]
flow:
  steps:
    - {velocity: 0.3, duration: 0.4}
    - {velocity: 0.45, duration: 0.4}
    - {velocity: 0.6, duration: 0.4}
  settle_duration: 0.1
coupling:
  # A fixed coupling step: the explicit coupling is stable at 1/70 of the spheres' relaxation
  # time (0.34 s for the smallest), which the rule below allows.
  interval: 0.005
  max_relaxation_ratio: 0.02
  preflow: {max_time: 0.2, window: 0.05}
  one_way: {enabled: false}
  heartbeat_timeout: 10
  startup_timeout: 20
dem:
  scenario: particles
  contact:
    rolling_resistance: true
    stone: {kn: 1.0e5, ks: 1.0e5, mu: 0.5, mu_roll: 0.05}
    wall: {kn: 1.0e5, ks: 1.0e5, mu: 0.5, mu_roll: 0.05}
  particles:
    - {position: [0.06, 0.035, 0.015], radius: 0.015, density: 2650}
    - {position: [0.12, 0.08, 0.02], radius: 0.02, density: 2650}
    - {position: [0.18, 0.125, 0.0175], radius: 0.0175, density: 2650}
    - {position: [0.09, 0.17, 0.0125], radius: 0.0125, density: 2650}
  walls:
    planes:
      - {point: [0, 0, 0], normal: [0, 0, 1]}       # the floor
      - {point: [0.39, 0, 0], normal: [-1, 0, 0]}   # an end plate (never reached)
cfd:
  turbulence: {model: mixing-length}
  solver: {pressure: pcg-ic}
  boundary:
    xmin: {type: inlet}
    xmax: {type: outlet}
    zmax: {type: free-slip}
output:
  interval: 0.1
  fields: false
