# ArmorFlow default scenario: a short reach of the seed paper's flume (1.47 m wide, 1.30 m water
# depth) with a 1:1 revetment of CP90/250 armor stones against the left wall (y = 0) on a rigid
# core, under two flow steps. Coordinates: x along the flow, y across from the left wall, z up.
# Small enough to run in a few minutes on 2 cores (the full flume campaigns are issue 5).
run:
  name: default
  progress_interval: 5

grid:                       # the CFD grid (cells of 5 cm: about half a stone)
  origin: [-0.3, 0.0, 0.0]
  spacing: [0.05, 0.049, 0.05]
  counts: [24, 30, 26]

fluid: {density: 1000, viscosity: 1.0e-3}
gravity: [0, 0, -9.81]

flow:
  steps:
    - {velocity: 1.0, duration: 0.5}
    - {velocity: 1.7, duration: 0.5}
  settle_duration: 0.1

coupling:
  preflow: {max_time: 3.0, min_time: 0.5, window: 0.5, residual_tolerance: 1.0e-4,
            probe_change_tolerance: 2.0e-3,
            steps_per_request: 10}   # ten CFD steps per exchange (docs/coupler.md)
  one_way: {enabled: true, duration: 0.05}
  # Both solvers at once (the DEM takes the forces of the step before): the two-way stage took
  # 12.3 s wall instead of 17.2 s staggered (docs/flume.md, session 16). Here the CFD is the
  # slower solver, and its next request goes out as soon as the DEM's state is in (session 17).
  scheme: parallel
  forces:
    drag: {law: di_felice}
    interpolation: trilinear

dem:
  scenario: revetment
  contact:                  # the seed paper's calibrated linear model
    stone: {kn: 1.0e8, ks: 1.0e8, mu: 5.5, beta_n: 0.4, beta_s: 0.4}
    wall: {kn: 1.0e8, ks: 1.0e8, mu: 5.5, beta_n: 0.4, beta_s: 0.4}
  porosity:
    method: exact
    smoothing_length: 0.05
  revetment:
    length: 0.6
    slope: 1.0
    crest_height: 0.4
    toe_y: 0.6
    density: 2650
    balls_per_clump: 8
    seed: 1

cfd:
  boundary:
    xmin: {type: inlet}
    xmax: {type: outlet}
    ymin: {type: wall}
    ymax: {type: wall}
    zmin: {type: wall}
    zmax: {type: free-slip}   # the water surface as a rigid lid
  inlet: {profile: power}
  porosity: {min: 0.1, maxRate: 2.0}
  obstacles:
    prisms:                   # the rigid core of the 1:1 slope under the armor layer
      - {xMin: 0.0, xMax: 0.6, yz: [0.0, 0.0, 0.6, 0.0, 0.2, 0.4]}
      - {xMin: 0.0, xMax: 0.6, yz: [0.0, 0.0, 0.2, 0.4, 0.0, 0.4]}
  probes:                     # named as in the paper: cm from the left wall - cm above the bottom
    - {name: "030-080", position: [0.3, 0.30, 0.80]}
    - {name: "070-040", position: [0.3, 0.70, 0.40]}
    - {name: "100-080", position: [0.3, 1.00, 0.80]}
    - {name: "030-080-FM+0.6", position: [0.85, 0.30, 0.80]}

output:
  interval: 0.1
