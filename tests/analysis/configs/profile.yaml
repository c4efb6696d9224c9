# An open channel resolved over height, without stones, for the diagnosis tests of the flow
# candidates (tests/analysis/test_diagnose.cpp, docs/diagnosis.md): 2 m long, 0.2 m deep in 20
# cells of 1 cm (one cell of 0.1 m across, free-slip sides: a vertical slice), smooth bed,
# free-slip surface, uniform inlet at 1.5 and 3 m/s, mixing-length closure. ADV probes at four
# stations (A-D: x = 0.45, 0.95, 1.45, 1.95 m) and seven heights each ("A-005" = station A, 5 mm
# above the bed): the profile over height that tells a rough bed (slower near the bed, faster
# above), another closure (k-epsilon: the boundary layer grows from the inlet's turbulence, the
# lowest probe slower and the next ones faster) and a probe calibration error (every speed
# scaled) apart. Each pre-flow ends after at most 1 s (the flow-through time is 0.7-1.3 s): the
# profiles need not be fully developed, only the same in data and model.
run:
  name: profile
  progress_interval: 0
grid:
  origin: [0.0, 0.0, 0.0]
  spacing: [0.1, 0.1, 0.01]
  counts: [20, 1, 20]
fluid:
  density: 1000
  viscosity: 1.0e-3
gravity: [0, 0, -9.81]
flow:
  steps:
    - {velocity: 1.5, duration: 0.1}
    - {velocity: 3.0, duration: 0.1}
  settle_duration: 0.001
coupling:
  interval: 0   # the CFD's stable step (no stones: no relaxation rule)
  preflow: {max_time: 1.0, min_time: 0.3, window: 0.2}
  one_way: {enabled: false}
  heartbeat_timeout: 10
  startup_timeout: 20
dem:
  scenario: particles
  particles: []
  time_step: 0.001   # no bodies to derive it from
cfd:
  solver: {pressure: pcg-ic}   # the multigrid does not pay on 400 cells
  turbulence: {model: mixing-length}
  boundary:
    xmin: {type: inlet}
    xmax: {type: outlet}
    ymin: {type: free-slip}
    ymax: {type: free-slip}
    zmin: {type: wall}
    zmax: {type: free-slip}
  probes:
    - {name: "A-005", position: [0.45, 0.05, 0.005]}
    - {name: "A-015", position: [0.45, 0.05, 0.015]}
    - {name: "A-025", position: [0.45, 0.05, 0.025]}
    - {name: "A-035", position: [0.45, 0.05, 0.035]}
    - {name: "A-055", position: [0.45, 0.05, 0.055]}
    - {name: "A-085", position: [0.45, 0.05, 0.085]}
    - {name: "A-155", position: [0.45, 0.05, 0.155]}
    - {name: "B-005", position: [0.95, 0.05, 0.005]}
    - {name: "B-015", position: [0.95, 0.05, 0.015]}
    - {name: "B-025", position: [0.95, 0.05, 0.025]}
    - {name: "B-035", position: [0.95, 0.05, 0.035]}
    - {name: "B-055", position: [0.95, 0.05, 0.055]}
    - {name: "B-085", position: [0.95, 0.05, 0.085]}
    - {name: "B-155", position: [0.95, 0.05, 0.155]}
    - {name: "C-005", position: [1.45, 0.05, 0.005]}
    - {name: "C-015", position: [1.45, 0.05, 0.015]}
    - {name: "C-025", position: [1.45, 0.05, 0.025]}
    - {name: "C-035", position: [1.45, 0.05, 0.035]}
    - {name: "C-055", position: [1.45, 0.05, 0.055]}
    - {name: "C-085", position: [1.45, 0.05, 0.085]}
    - {name: "C-155", position: [1.45, 0.05, 0.155]}
    - {name: "D-005", position: [1.95, 0.05, 0.005]}
    - {name: "D-015", position: [1.95, 0.05, 0.015]}
    - {name: "D-025", position: [1.95, 0.05, 0.025]}
    - {name: "D-035", position: [1.95, 0.05, 0.035]}
    - {name: "D-055", position: [1.95, 0.05, 0.055]}
    - {name: "D-085", position: [1.95, 0.05, 0.085]}
    - {name: "D-155", position: [1.95, 0.05, 0.155]}
output:
  interval: 0.05   # a step needs a two-way snapshot before its settle snapshot
  fields: false
