# A sphere settling next to a moving wall, for the lift test of the diagnosis
# (tests/analysis/test_diagnose.cpp, docs/diagnosis.md): settle.yaml's sphere (d = 10 mm,
# 2650 kg/m^3) and liquid (1000 kg/m^3, 0.5 Pa s) in a closed box 8 x 4 x 16 cm (cells of 1 cm
# across the wall, 2 cm elsewhere) whose xmax wall starts moving upwards at 0.1 m/s at t = 0 (an
# impulsively started plate, Stokes' first problem: the shear layer grows as sqrt(nu t), 1.2 cm
# after 0.3 s). The sphere, released 1.5 cm from that wall, falls through the shear: with its
# slip w (settling, about 0.13 m/s) and the vorticity of the layer, the Saffman-Mei lift
# C_L 1.615 d^2 sqrt(rho mu/|omega|) C (w x omega) pushes it across (along x, towards the wall),
# which neither drag, density, added mass nor the wall correction does (they act along the
# fall). Tracked every 2.5 ms for 0.3 s (PTV-like noise: 0.2 mm, 2 mm/s).
run:
  name: shear
  progress_interval: 0
grid:
  origin: [0.0, 0.0, 0.0]
  spacing: [0.01, 0.02, 0.02]
  counts: [8, 2, 8]
fluid:
  density: 1000
  viscosity: 0.5
gravity: [0, 0, -9.81]
flow:
  steps:
    - {velocity: 0.0, duration: 0.3}   # no inflow: the box is closed, the wall drives the flow
  settle_duration: 0.001
coupling:
  preflow: {enabled: false}   # the wall starts with the sphere's release
  one_way: {enabled: false}
  interval: 0.0025            # fixed, as settle.yaml (1/12 of the relaxation time)
  max_relaxation_ratio: 0.15
  heartbeat_timeout: 10
  startup_timeout: 20
  forces: {interpolation: trilinear}
dem:
  scenario: particles
  contact:
    stone: {kn: 1.0e4, ks: 1.0e4, mu: 0.5}
    wall: {kn: 1.0e4, ks: 1.0e4, mu: 0.5}
  particles:
    - {position: [0.065, 0.02, 0.14], radius: 0.005, density: 2650}
  walls:
    planes:
      - {point: [0, 0, 0], normal: [0, 0, 1]}
      - {point: [0, 0, 0.16], normal: [0, 0, -1]}
      - {point: [0, 0, 0], normal: [1, 0, 0]}
      - {point: [0.08, 0, 0], normal: [-1, 0, 0]}
      - {point: [0, 0, 0], normal: [0, 1, 0]}
      - {point: [0, 0.04, 0], normal: [0, -1, 0]}
cfd:
  solver: {pressure: pcg-ic}
  boundary:
    xmax: {type: wall, velocity: [0, 0, 0.1]}   # m/s, tangential: upwards
output:
  interval: 0.0025
  fields: false
