# Solver swap: tiny.yaml with ArmorFlow's CFD replaced by an independent program speaking the
# protocol (tests/integration/analytic_cfd.py, "analytic-logwall-py": a prescribed rough-bed
# log-law flow, Schiller-Naumann drag + buoyancy). Only the services.cfd and cfd sections differ
# from tiny.yaml, plus:
#   * fluid.viscosity 1e-2 Pa s (instead of water's 1e-3) and flow steps 0.3 and 1.0 m/s, so that
#     the particle Reynolds number Re = rho d |u - v| / mu is ~410 in the first step (the
#     Schiller-Naumann branch, Re <= 1000) and ~1360 in the second (the Newton branch, Cd = 0.44);
#   * coupling.forces.drag.law schiller_naumann, so the one-way stage (forces computed by the DEM
#     from the flow field the CFD hands over) uses the same drag law as the two-way stage.
# services.cfd.program must be an absolute command line; the test passes it with --set:
#   armorflow run tests/integration/configs/swap_analytic.yaml --out DIR \
#     --set services.cfd.program="/usr/bin/python3 $PWD/tests/integration/analytic_cfd.py"
run:
  name: swap_analytic
  progress_interval: 0
grid:
  origin: [0.0, 0.0, 0.0]
  spacing: [0.05, 0.05, 0.05]
  counts: [8, 4, 4]
fluid:
  density: 1000
  viscosity: 1.0e-2
gravity: [0, 0, -9.81]
flow:
  steps:
    - {velocity: 0.3, duration: 0.1}
    - {velocity: 1.0, duration: 0.1}
  settle_duration: 0.02
coupling:
  preflow: {max_time: 0.3, window: 0.1}
  one_way: {enabled: true, duration: 0.02}
  heartbeat_timeout: 5
  startup_timeout: 10
  forces:
    drag: {law: schiller_naumann}
services:
  cfd:
    solver: external
    program: "/usr/bin/python3 tests/integration/analytic_cfd.py"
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
  # analytic-logwall-py's own keys (the coupler passes this section on unvalidated).
  roughness: 0.01   # m, roughness length z0 of u = (u*/kappa) ln(z/z0)
  probes:
    - {name: "010-010", position: [0.2, 0.1, 0.1]}
    - {name: "010-015", position: [0.3, 0.1, 0.15]}
output:
  interval: 0.05
