# A small version of the flume scenario (configs/flume/) for the end-to-end CI test
# (tests/integration/test_flume.cpp): a 0.4 m reach, 0.5 m wide, 0.3 m deep, a 1:1 revetment of
# a few small stones (Dn ~ 3-4 cm) on a ramped rigid core, two short flow steps with settling.
run:
  name: flume-tiny
  progress_interval: 0
grid:
  origin: [-0.2, 0.0, 0.0]
  spacing: [0.05, 0.05, 0.05]
  counts: [16, 10, 6]
fluid: {density: 1000, viscosity: 1.0e-3}
gravity: [0, 0, -9.81]
flow:
  steps:
    - {velocity: 0.4, duration: 0.15}
    - {velocity: 1.2, duration: 0.15}
  settle_duration: 0.05
coupling:
  preflow: {max_time: 0.3, min_time: 0.1, window: 0.1}
  one_way: {enabled: true, duration: 0.02}
  # The fluctuation drag filtered by the admittance: its epsilon travels in the one-way flow
  # (flow_epsilon) and is used by the DEM's and the CFD's force models alike. The bed lift
  # (velocity gradient of the frozen or live flow) likewise, in both stages.
  forces:
    turbulent_dispersion: {enabled: true, admittance: vickery}
    bed_lift: {enabled: true}
  heartbeat_timeout: 10
  startup_timeout: 60
dem:
  scenario: revetment
  contact:
    stone: {kn: 1.0e6, ks: 1.0e6, mu: 5.5, beta_n: 0.4, beta_s: 0.4}
    wall: {kn: 1.0e6, ks: 1.0e6, mu: 5.5, beta_n: 0.4, beta_s: 0.4}
  porosity: {method: exact, smoothing_length: 0.03}
  revetment:
    length: 0.4
    width: 0.5
    slope: 1.0
    crest_height: 0.12
    toe_y: 0.22
    ramp_upstream: 0.1
    ramp_downstream: 0.1
    layer_thickness: 0.06
    toe_wall_height: 0.03
    density: 2650
    grading: {mean_mass: 0.08, sd_mass: 0.03, sieve_min: 0.03, sieve_max: 0.05}
    balls_per_clump: 4
    templates_per_shape: 1
    stone_count: 8
    seed: 3
    settle: {max_time: 1.0}
cfd:
  boundary:
    xmin: {type: inlet}
    xmax: {type: outlet}
    ymin: {type: wall}
    ymax: {type: wall}
    zmin: {type: wall}
    zmax: {type: free-slip}
  inlet: {profile: power}
  turbulence: {model: k-epsilon}   # as the flume configs: probes carry k (check_flume_run.py)
  obstacles:
    prisms:
      - {xMin: 0.0, xMax: 0.4, rampUpstream: 0.1, rampDownstream: 0.1,
         yz: [0.0, 0.0, 0.22, 0.0, 0.10, 0.12]}
      - {xMin: 0.0, xMax: 0.4, rampUpstream: 0.1, rampDownstream: 0.1,
         yz: [0.0, 0.0, 0.10, 0.12, 0.0, 0.12]}
  probes:
    - {name: "010-020-FM+0.2", position: [0.2, 0.10, 0.20]}
    - {name: "030-015-FM+0.2", position: [0.2, 0.30, 0.15]}
    - {name: "030-015-FM+0.5", position: [0.5, 0.30, 0.15]}
output:
  interval: 0.05
