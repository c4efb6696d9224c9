# The seed paper's full-scale flume test (BAW Hamburg; ../shared/reference/README.md), slope 1:1.
# Flume cross-section 1.47 m wide, water depth 1.30 m (the water surface as a rigid free-slip
# lid). Coordinates: x along the flow (flume metres FM, x = 0 at the upstream end of the
# revetment), y across from the left wall (the revetment's wall), z up from the bottom.
#
# Revetment (docs/revetment.md): rigid core with a berm 0.45 m high from the wall to y = 0.30 m,
# then the 1:1 slope down to the toe at y = 0.75 m (the armor layer ends against a toe wall at
# y = 0.90 m); two-stone-thick armor layer (0.218 m = 2 Dn50)
# of CP90/250 stones, density 2650 kg/m^3 (2300: --set dem.revetment.density=2300); ramps of
# 0.5 m at both ends narrow and widen the flow section; 1.5 m of straight flume before and
# after. The paper's calibrated linear contact model (mu 5.5, kn = ks = 1e8 N/m, beta 0.4).
#
# Flow schedule: the paper's four steps v ~ 1.0, 1.4, 1.7, 2.0 m/s, 40 s each, the flow stopped
# and the stones left to settle between steps (the revetment is not rebuilt). v is the mean
# velocity in the narrowed section over the revetment (the flume reached 1.5 m/s at most in the
# free section, "more where obstructed"): the free section is 1.911 m^2, core and armor layer
# block 0.43 m^2, so the inlet (free-section) bulk velocity is 0.776 v.
# Run: armorflow run configs/flume/flume-1to1.yaml --out runs/flume-1to1
# Plots: /usr/bin/python3 scripts/flume_report.py runs/flume-1to1   (docs/flume.md)
run:
  name: flume-1to1
  progress_interval: 10

grid:                       # CFD cells 0.10 x 0.0735 x 0.065 m (about 0.7-0.9 Dn50)
  origin: [-1.5, 0.0, 0.0]
  spacing: [0.10, 0.0735, 0.065]
  counts: [55, 20, 20]

fluid: {density: 1000, viscosity: 1.0e-3}
gravity: [0, 0, -9.81]

flow:
  steps:                    # inlet bulk velocity = 0.776 x (1.0, 1.4, 1.7, 2.0) m/s
    - {velocity: 0.776, duration: 40}
    - {velocity: 1.086, duration: 40}
    - {velocity: 1.319, duration: 40}
    - {velocity: 1.552, duration: 40}
  settle_duration: 1.0

coupling:
  preflow: {max_time: 10.0, min_time: 2.0, window: 1.0, residual_tolerance: 1.0e-4,
            probe_change_tolerance: 5.0e-3,
            steps_per_request: 10}   # ten CFD steps per exchange (docs/coupler.md)
  # The developed flow's loads reach the stones over a 2 s half-cosine ramp (about 4 particle
  # relaxation times) instead of at once: with the full load as a step, most of the stones that
  # moved in a step moved in its first second (docs/flume.md, "The sudden start").
  one_way: {enabled: true, duration: 2.2, ramp: 2.0}
  # Both solvers at once (forces lag one coupling step; until session 16 a bug ran it staggered,
  # docs/flume.md). The interval is the CFD's Courant step
  # (8.3 ms = 0.017 tau_p, tau_p = 0.49 s): the drag is held for at most 1.7 % of the stones'
  # relaxation time; against the CFDEM default 0.005 (2.4 ms) a 1.54 m/s trial gave the same
  # displaced counts within scatter and probe means within 0.5 % (2.5 % at the probe nearest
  # the stones), and halved the CFD's share (docs/flume.md, "Scale and speed").
  scheme: parallel
  max_relaxation_ratio: 0.02
  forces:
    drag: {law: di_felice}
    interpolation: trilinear
    # The drag of the modelled fluctuation u' = sqrt(2k/3) z, filtered by the stone's
    # admittance: eddies smaller than the stone (L = C_mu^0.75 k^1.5/eps, 13-22 mm at the stones
    # against 109 mm stones) average out over its face, so it feels u' x sqrt(R) = 0.4-0.5 u'
    # (docs/forces.md). Unfiltered it shook the buried stones (the porous k-epsilon's k acts on
    # every stone) and moved the 1:3 more than the 1:1; off, both slopes held until 2.0 m/s.
    # Filtered, the 1:1 starts to move at 1.7 m/s and the 1:3 only loses single stones (session 6
    # campaigns, docs/flume.md). admittance: none for the unfiltered u', enabled: false for none.
    turbulent_dispersion: {enabled: true, admittance: vickery}

dem:
  scenario: revetment
  # Step = 0.4 x the critical step (sqrt of the smallest stone's rotational effective mass over
  # kn): 8 steps per contact duration in that stiffest (tangential) mode, 10-15 in the normal
  # mode; 0.2 gave the same displaced counts within one stone in a 2.0 m/s trial.
  safety_factor: 0.4
  contact:                  # the seed paper's calibrated linear model
    stone: {kn: 1.0e8, ks: 1.0e8, mu: 5.5, beta_n: 0.4, beta_s: 0.4}
    wall: {kn: 1.0e8, ks: 1.0e8, mu: 5.5, beta_n: 0.4, beta_s: 0.4}
  porosity:
    method: exact
    # Gaussian smoothing over one stone (sigma = Dn50, session 13; 0.05 m until then): with half a
    # stone a stone that starts or slides changes a few cells' porosity at once, and a complete 1:1
    # layer slid in a cascade at 1.4 m/s under the pressure pulses (10-26 kPa/m) of its moving
    # stones; with one stone no layer of six (three per slope) slid (docs/flume.md, sessions 12-13).
    smoothing_length: 0.109
  revetment:
    length: 2.5
    width: 1.47
    slope: 1.0
    crest_height: 0.45
    toe_y: 0.75
    ramp_upstream: 0.5
    ramp_downstream: 0.5
    density: 2650
    balls_per_clump: 8
    seed: 1
    # Built as a two-stone layer down to the toe (session 10, docs/flume.md): each stone placed
    # at the spot of 16 nearest the core (the layer filled from its lowest gap, not rained into
    # piles), and the layer ending in its end face through the core toe against a toe wall as
    # high as the layer there (t cos(alpha) = 0.154 m) instead of thinning out in a wedge of single
    # stones on the flume floor.
    placement_candidates: 16
    # Stones that rolled onto the flume floor during the build are put back into the layer's
    # lowest gaps (session 11), so the layer is complete (the 1:1 had been two stones thick only
    # at the toe, 16.5 % of its core bare from above; now about 7 %).
    replace_loose_stones: true
    toe_wall_position: end_face
    toe_wall_height: 0.154
    # Undamped settling on the 1:1 slope: the damped build (local damping 0.7, porosity 0.474,
    # one stone still rolling at 0.057 m/s) slumped 3 s into the two-way stage at 1.0 m/s
    # (172 of 245 stones > 0.5 Dn50, session 4), while the undamped build (porosity 0.52) stood
    # through 40 s at 1.0 m/s (4 stones > 0.5 Dn50, session 3). With the toe beam and the
    # put-back stones the damped build no longer slumps (three seeds, session 18): half as many
    # stones are put back (24-30 of 245, undamped 50-57), but its layers move only at 2.0 m/s
    # (9-11 stones beyond 0.25 Dn50; at 1.7 m/s 0, 1 and 10), later than the flume's onset at
    # 1.7 m/s, so the 1:1 stays undamped (porosity 0.44-0.46 either way). docs/flume.md.
    settle: {local_damping: 0.0}

cfd:
  boundary:
    xmin: {type: inlet}
    xmax: {type: outlet}
    ymin: {type: wall}
    ymax: {type: wall}
    zmin: {type: wall}
    zmax: {type: free-slip}   # the water surface as a rigid lid
  inlet: {profile: power}
  # Standard k-epsilon (smooth flume walls and bottom; the stones' own porous terms from their
  # Sauter diameter): the paper's model had no turbulence. Inlet intensity 5 %.
  turbulence: {model: k-epsilon}
  porosity: {min: 0.1, maxRate: 2.0}
  obstacles:
    prisms:                   # the rigid core (berm + 1:1 slope), ramped as the DEM's core
      - {xMin: 0.0, xMax: 2.5, rampUpstream: 0.5, rampDownstream: 0.5,
         yz: [0.0, 0.0, 0.75, 0.0, 0.30, 0.45]}
      - {xMin: 0.0, xMax: 2.5, rampUpstream: 0.5, rampDownstream: 0.5,
         yz: [0.0, 0.0, 0.30, 0.45, 0.0, 0.45]}
  probes:                     # "yyy-zzz" = cm from the left wall - cm above the bottom, at FM x
    - {name: "030-100-FM-1.0", position: [-1.0, 0.30, 1.00]}
    - {name: "070-060-FM-1.0", position: [-1.0, 0.70, 0.60]}
    - {name: "100-040-FM-1.0", position: [-1.0, 1.00, 0.40]}
    - {name: "030-100-FM+0.5", position: [0.5, 0.30, 1.00]}
    - {name: "070-060-FM+0.5", position: [0.5, 0.70, 0.60]}
    - {name: "100-040-FM+0.5", position: [0.5, 1.00, 0.40]}
    - {name: "030-100-FM+1.25", position: [1.25, 0.30, 1.00]}
    - {name: "070-060-FM+1.25", position: [1.25, 0.70, 0.60]}
    - {name: "100-040-FM+1.25", position: [1.25, 1.00, 0.40]}
    - {name: "120-080-FM+1.25", position: [1.25, 1.20, 0.80]}
    - {name: "030-100-FM+2.0", position: [2.0, 0.30, 1.00]}
    - {name: "070-060-FM+2.0", position: [2.0, 0.70, 0.60]}
    - {name: "100-040-FM+2.0", position: [2.0, 1.00, 0.40]}
    - {name: "070-060-FM+3.0", position: [3.0, 0.70, 0.60]}

output:
  interval: 1.0

checkpoint: {interval: 20.0, keep: 2}   # a campaign takes hours: 'armorflow resume RUN_DIR'
