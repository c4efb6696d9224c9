# A tiny coupled case for the integration tests: four spheres resting on the floor of a short
# channel, 0.3 m/s then 0.5 m/s. Runs in seconds.
run:
  name: tiny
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
    - {velocity: 0.3, duration: 0.1}
    - {velocity: 0.5, duration: 0.1}
  settle_duration: 0.02
coupling:
  preflow: {max_time: 0.3, window: 0.1}
  one_way: {enabled: true, duration: 0.02}
  heartbeat_timeout: 5
  startup_timeout: 10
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
  boundary:
    xmin: {type: inlet}
    xmax: {type: outlet}
    zmax: {type: free-slip}
  probes:
    - {name: "010-010", position: [0.2, 0.1, 0.1]}
    - {name: "010-015", position: [0.3, 0.1, 0.15]}
output:
  interval: 0.05
