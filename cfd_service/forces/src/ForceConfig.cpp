#include "armorflow/fluid/ForceConfig.hpp"

#include "armorflow/common/Error.hpp"
#include "armorflow/fluid/DragLawRegistry.hpp"

namespace armorflow::fluid {

void declareForceConfig(armorflow::config::Schema& schema) {
  const ForceSettings d;  // the defaults live in one place
  schema.choice("drag.law", d.dragLaw, dragLawNames(),
                "drag correlation (see docs/forces.md for formulas and references)");
  schema.number("drag.correction_factor", d.dragCorrectionFactor, 0.0, 100.0, "-",
                "multiplier on the drag (and turbulent drag), for calibration/diagnosis");
  schema.boolean("drag.semi_implicit", d.semiImplicitDrag,
                 "the fluid sees the drag's reaction -beta (u - v) with beta u implicit (CFDEM's "
                 "Ksl): stable at any beta dt / (rho eps V); false = explicit (unstable above 2)");
  schema.boolean(
      "drag.held_bed", d.heldBedDrag,
      "in the pre-flow the fluid feels the drag of the particles held at rest, so the "
      "developed flow is the flow through the bed; false = the held bed is porosity only");
  schema.choice("interpolation", std::string(toString(d.interpolation)), {"centre", "trilinear"},
                "fluid-to-particle interpolation and force distribution; must match the porosity "
                "method: centre for 'centre', trilinear for 'exact'/smoothed methods");
  schema.number("min_porosity", d.minPorosity, 0.01, 1.0, "-",
                "porosity below this is raised to it for the force laws (counted as a warning)");
  schema.boolean("pressure_gradient.enabled", d.pressureGradient,
                 "pressure-gradient force -V grad(p_d), p_d the dynamic pressure");
  schema.boolean("buoyancy.enabled", d.buoyancy, "buoyancy -rho V g");
  schema.boolean("lift.enabled", d.lift.enabled, "Saffman-Mei shear lift");
  schema.number("lift.coefficient", d.lift.coefficient, 0.0, 10.0, "-",
                "factor C_L on the Saffman-Mei lift (1 = the law; calibration/diagnosis)");
  schema.boolean("bed_lift.enabled", d.bedLift.enabled,
                 "high-Re lift of a stone in the shear near a bed, 1/2 rho C_L A (u_T^2 - u_B^2) "
                 "towards the faster side (Wiberg & Smith 1985)");
  schema.number("bed_lift.coefficient", d.bedLift.coefficient, 0.0, 10.0, "-",
                "lift coefficient C_L of bed_lift (0.2: Chepil 1958; 0.178: Einstein & El-Samni "
                "1949)");
  schema.boolean("added_mass.enabled", d.addedMass.enabled, "added mass C_m rho V (Du/Dt - dv/dt)");
  schema.number("added_mass.coefficient", d.addedMass.coefficient, 0.0, 5.0, "-",
                "added-mass coefficient C_m (0.5 for an isolated sphere)");
  schema.boolean("history.enabled", d.history.enabled, "Basset history force");
  schema.number("history.window", d.history.window, 1e-6, 1e3, "s",
                "length of the relative-velocity history kept per particle");
  schema.integer("history.max_samples", static_cast<long>(d.history.maxSamples), 2, 1000000,
                 "history samples kept per particle at most (the oldest are dropped)");
  schema.boolean("wall_correction.enabled", d.wallCorrection.enabled,
                 "Faxen/Brenner Stokes-drag wall factors for the nearest of `walls`");
  schema.number("wall_correction.min_gap", d.wallCorrection.minGap, 1e-6, 10.0, "-",
                "smallest gap (h - a)/a used in the wall factors (they diverge at contact)");
  config::Schema wall;
  wall.vector3("point", std::nullopt, -1e6, 1e6, "m", "a point on the wall plane");
  wall.vector3("normal", std::nullopt, -1e6, 1e6, "-", "wall normal pointing into the fluid");
  schema.list("wall_correction.walls", wall, 0, 64, "plane walls for the wall correction");
  schema.boolean("turbulent_dispersion.enabled", d.turbulentDispersion.enabled,
                 "drag of turbulent fluctuations u' = sqrt(2k/3) z (needs k in the flow field)");
  schema.number("turbulent_dispersion.correlation_time", d.turbulentDispersion.correlationTime,
                1e-6, 1e3, "s", "Lagrangian correlation time T_L of u'");
  schema.integer("turbulent_dispersion.seed", static_cast<long>(d.turbulentDispersion.seed), 0,
                 4611686018427387904L, "seed of the counter-based generator of u'");
  schema.choice("turbulent_dispersion.admittance",
                std::string(toString(d.turbulentDispersion.admittance)), {"none", "vickery"},
                "share of sqrt(2k/3) that loads a particle: none = all; vickery = scaled by "
                "sqrt(R(sqrt(A)/L)), L = C_mu^0.75 k^1.5/eps, so eddies smaller than the stone "
                "average out (needs k-epsilon)");
  schema.boolean("rotational_drag.enabled", d.rotationalDrag.enabled,
                 "Stokes rotational drag torque pi mu d^3 (omega/2 - Omega_p)");
}

ForceSettings readForceSettings(const armorflow::config::Config& c) {
  ForceSettings s;
  s.dragLaw = c.string("drag.law");
  findDragLaw(s.dragLaw);  // a config read without schema validation still names the valid laws
  s.dragCorrectionFactor = c.number("drag.correction_factor");
  s.semiImplicitDrag = c.boolean("drag.semi_implicit");
  s.heldBedDrag = c.boolean("drag.held_bed");
  try {
    s.interpolation = interpolationMethodFromString(c.string("interpolation"));
  } catch (const Error& e) {
    throw configError(c.where("interpolation") + ": key 'interpolation': " + e.what());
  }
  s.minPorosity = c.number("min_porosity");
  s.pressureGradient = c.boolean("pressure_gradient.enabled");
  s.buoyancy = c.boolean("buoyancy.enabled");
  s.lift.enabled = c.boolean("lift.enabled");
  s.lift.coefficient = c.number("lift.coefficient");
  s.bedLift.enabled = c.boolean("bed_lift.enabled");
  s.bedLift.coefficient = c.number("bed_lift.coefficient");
  s.addedMass.enabled = c.boolean("added_mass.enabled");
  s.addedMass.coefficient = c.number("added_mass.coefficient");
  s.history.enabled = c.boolean("history.enabled");
  s.history.window = c.number("history.window");
  s.history.maxSamples = static_cast<std::size_t>(c.integer("history.max_samples"));
  s.wallCorrection.enabled = c.boolean("wall_correction.enabled");
  s.wallCorrection.minGap = c.number("wall_correction.min_gap");
  for (const auto& item : c.listItems("wall_correction.walls")) {
    const auto p = config::itemVector3(item, "point");
    const auto n = config::itemVector3(item, "normal");
    s.wallCorrection.walls.push_back({Vec3(p[0], p[1], p[2]), Vec3(n[0], n[1], n[2])});
  }
  s.turbulentDispersion.enabled = c.boolean("turbulent_dispersion.enabled");
  s.turbulentDispersion.correlationTime = c.number("turbulent_dispersion.correlation_time");
  s.turbulentDispersion.seed = static_cast<std::uint64_t>(c.integer("turbulent_dispersion.seed"));
  try {
    s.turbulentDispersion.admittance =
        admittanceFromString(c.string("turbulent_dispersion.admittance"));
  } catch (const Error& e) {
    throw configError(c.where("turbulent_dispersion.admittance") +
                      ": key 'turbulent_dispersion.admittance': " + e.what());
  }
  s.rotationalDrag.enabled = c.boolean("rotational_drag.enabled");
  validateForceSettings(s);
  return s;
}

}  // namespace armorflow::fluid
