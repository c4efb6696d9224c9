# A tiny channel for the diagnosis tests (tests/analysis/test_diagnose.cpp, docs/diagnosis.md):
# tests/integration/configs/tiny.yaml (four spheres on the floor of a short channel) with a
# turbulence closure (mixing length, so that the rough-wall law can act), three flow steps
# (0.2, 0.4, 0.6 m/s: the spheres roll in the last), ten ADV probes at three stations
# (A: x = 0.05 m before the spheres, B: x = 0.30 m behind them, C: x = 0.375 m; names "Sxxx-zzz"
# = station, cm from the ymin wall, cm above the floor) and shorter pre-flows.
run:
  name: channel
  progress_interval: 0
grid:
  origin: [0.0, 0.0, 0.0]
  spacing: [0.05, 0.05, 0.05]
  counts: [8, 4, 4]
fluid:
  density: 1000
  viscosity: 1.0e-3
gravity: [0, 0, -9.81]
flow:
  steps:
    - {velocity: 0.2, duration: 0.1}
    - {velocity: 0.4, duration: 0.1}
    - {velocity: 0.6, duration: 0.1}
  settle_duration: 0.02
coupling:
  # A fixed coupling step (about what the relaxation rule gives), so that the particle samples
  # stay at the same times when a candidate changes the relaxation time (stone density).
  interval: 0.0025
  max_relaxation_ratio: 0.01
  preflow: {max_time: 0.15, window: 0.05}
  one_way: {enabled: true, duration: 0.02}
  # The pre-flow bed transparent (porosity only), as these cases were designed: with the held
  # spheres' drag on the fluid (the default since the flume campaigns) the rough-bed case no
  # longer tells roughness (0.059 +- 0.032 m for a truth of 0.056 m) from the drag laws, the stone
  # density and rolling resistance - the held bed is a second near-bed resistance that slows the
  # flow at the spheres before they move, as a rough bed does (docs/diagnosis.md).
  forces:
    drag: {held_bed: false}
  heartbeat_timeout: 10
  startup_timeout: 20
dem:
  scenario: particles
  contact:
    stone: {kn: 1.0e5, ks: 1.0e5, mu: 0.5}
    wall: {kn: 1.0e5, ks: 1.0e5, mu: 0.5}
  particles:
    - {position: [0.10, 0.10, 0.02], radius: 0.02, density: 2650}
    - {position: [0.15, 0.10, 0.02], radius: 0.02, density: 2650}
    - {position: [0.20, 0.10, 0.02], radius: 0.02, density: 2650}
    - {position: [0.25, 0.10, 0.02], radius: 0.02, density: 2650}
  walls:
    planes:
      - {point: [0, 0, 0], normal: [0, 0, 1]}
cfd:
  turbulence: {model: mixing-length}
  boundary:
    xmin: {type: inlet}
    xmax: {type: outlet}
    zmax: {type: free-slip}
  probes:
    - {name: "A005-005", position: [0.05, 0.05, 0.05]}
    - {name: "A010-015", position: [0.05, 0.10, 0.15]}
    - {name: "B005-005", position: [0.3, 0.05, 0.05]}
    - {name: "B005-010", position: [0.3, 0.05, 0.10]}
    - {name: "B005-015", position: [0.3, 0.05, 0.15]}
    - {name: "B010-005", position: [0.3, 0.10, 0.05]}
    - {name: "B010-010", position: [0.3, 0.10, 0.10]}
    - {name: "B010-015", position: [0.3, 0.10, 0.15]}
    - {name: "C005-002", position: [0.375, 0.05, 0.025]}
    - {name: "C010-017", position: [0.375, 0.10, 0.175]}
output:
  interval: 0.05
