#include "armorflow/cfd/CfdConfig.hpp"

#include <limits>

#include "armorflow/cfd/ConvectionScheme.hpp"
#include "armorflow/cfd/PressureSolver.hpp"
#include "armorflow/cfd/TurbulenceModel.hpp"
#include "armorflow/common/Error.hpp"
#include "armorflow/common/Log.hpp"

namespace armorflow::cfd {
namespace {

constexpr double kInf = std::numeric_limits<double>::max();
const char* kFaces[6] = {"xmin", "xmax", "ymin", "ymax", "zmin", "zmax"};

BoundaryType boundaryType(const std::string& s) {
  if (s == "wall") return BoundaryType::Wall;
  if (s == "inlet") return BoundaryType::Inlet;
  if (s == "outlet") return BoundaryType::Outlet;
  if (s == "outflow") return BoundaryType::Outflow;
  if (s == "free-slip") return BoundaryType::FreeSlip;
  return BoundaryType::Symmetry;
}

Vec3 toVec(const std::array<double, 3>& a) { return Vec3(a[0], a[1], a[2]); }

double optNumber(const YAML::Node& item, const char* field, double def) {
  if (!item[field]) return def;
  return config::itemNumber(item, field);
}

}  // namespace

void declareCfdConfig(config::Schema& s) {
  s.number("fluid.density", 1000.0, 1e-3, 1e5, "kg/m^3", "fluid density rho");
  s.number("fluid.viscosity", 1e-3, 1e-9, 1e3, "Pa s", "dynamic viscosity mu");
  s.vector3(
      "gravity", std::array<double, 3>{0.0, 0.0, -9.81}, -1e3, 1e3, "m/s^2",
      "gravity; absorbed in the dynamic pressure p_d = p - rho g.x (exported pressure is p_d)");
  for (int f = 0; f < 6; ++f) {
    const std::string b = std::string("boundary.") + kFaces[f];
    s.choice(b + ".type", "wall", {"wall", "inlet", "outlet", "outflow", "free-slip", "symmetry"},
             std::string("boundary condition on the ") + kFaces[f] +
                 " face (ignored for z in 2D runs, nz = 1)");
    s.vector3(b + ".velocity", std::array<double, 3>{0.0, 0.0, 0.0}, -1e3, 1e3, "m/s",
              "tangential velocity of a moving wall (lid)");
    s.number(b + ".pressure", 0.0, -1e9, 1e9, "Pa", "dynamic pressure p_d of an outlet");
    s.number(b + ".roughness", 0.0, 0.0, 10.0, "m",
             "equivalent sand roughness ks of a wall (wall functions; typically 2-3 D50)");
    s.choice(b + ".backflow", "total-pressure", {"total-pressure", "zero-gradient"},
             "inflow through an outlet: total-pressure (p_face = p - rho u_n^2/2 on inflowing "
             "faces, bounds a recirculation reaching the outlet) or zero-gradient (plain fixed "
             "pressure)");
  }
  s.number("inlet.velocity", 0.0, -100.0, 100.0, "m/s",
           "initial bulk inlet velocity (the flow schedule sets it at run time; 0 = stopped)");
  s.choice("inlet.profile", "uniform", {"uniform", "power", "log", "parabolic"},
           "inlet velocity profile, normalised to the bulk velocity");
  s.choice("inlet.profileAxis", "z", {"x", "y", "z"},
           "coordinate along which the profile varies (wall at its lower end)");
  s.number("inlet.powerExponent", 1.0 / 7.0, 0.01, 1.0, "-", "exponent n of u ~ y^n");
  s.number("inlet.roughness", 0.0, 0.0, 10.0, "m",
           "ks of the log-law inlet profile (z0 = ks/30); 0 = 1e-3 of the depth");
  s.choice("scheme.convection", "quick", convectionSchemeNames(),
           "convection scheme of the momentum equations (deferred correction on upwind)");
  s.choice("solver.algorithm", "simplec", {"simple", "simplec"},
           "pressure-velocity coupling: SIMPLE (Patankar & Spalding 1972) or SIMPLEC "
           "(Van Doormaal & Raithby 1984)");
  s.choice("solver.pressure", "mgcg", pressureSolverNames(),
           "linear solver of the pressure-correction equation");
  s.number("solver.pressureRelTol", 0.05, 1e-12, 1.0, "-",
           "L2 residual reduction of the pressure solve per SIMPLE iteration");
  s.integer("solver.pressureMaxIter", 200, 1, 100000, "iterations of the pressure solver");
  s.integer("solver.momentumSweeps", 2, 1, 100,
            "symmetric red-black Gauss-Seidel sweeps per momentum solve");
  s.number("relaxation.velocity", 0.9, 0.01, 1.0, "-",
           "momentum under-relaxation in steady SIMPLE(C) (< 1 for SIMPLEC)");
  s.number("relaxation.pressure", 1.0, 0.01, 1.0, "-",
           "pressure relaxation (1 for SIMPLEC; ~0.3 for SIMPLE)");
  s.number("relaxation.transientVelocity", 1.0, 0.01, 1.0, "-",
           "momentum under-relaxation in the outer iterations of a time step");
  s.integer("steady.maxIterations", 20000, 1, 10000000, "SIMPLE iterations of solveSteady");
  s.number("steady.tolerance", 1e-6, 1e-14, 1.0, "-",
           "normalised residual (max of momentum and continuity, docs/cfd.md) ending solveSteady");
  s.number("steady.pseudoCourant", 50.0, 0.0, 1e12, "-",
           "pseudo-time step of steady SIMPLE in units of h_min / u_ref (0 = off); no effect on "
           "the converged solution, keeps starts from rest well conditioned");
  s.integer("transient.maxOuterIterations", 30, 1, 10000, "outer iterations per time step");
  s.number("transient.tolerance", 1e-5, 1e-14, 1.0, "-",
           "normalised residual ending the outer iterations of a time step");
  s.number("divergenceLimit", 1e8, 10.0, 1e300, "-",
           "residual growth (over the best so far) treated as divergence (numerical error)");
  s.number("speedLimit", 10.0, 0.0, 1e12, "-",
           "a face velocity above this factor x the reference speed (largest |inlet bulk "
           "velocity| so far, wall speeds) is a numerical error naming cell and time; 0 = off");
  s.number("timeStep.courant", 0.5, 1e-3, 100.0, "-", "Courant number of stableTimeStep()");
  s.number("timeStep.viscousNumber", 0.5, 1e-3, 1e6, "-",
           "viscous number nu dt sum(1/h^2) of stableTimeStep()");
  s.number("timeStep.max", 1.0, 1e-12, 1e6, "s", "upper bound of stableTimeStep()");
  s.number("porosity.min", 0.1, 1e-6, 1.0, "-",
           "porosities below are clamped to this value (counted warning); 0 never divides");
  s.number("porosity.relaxationTime", 0.0, 0.0, 1e6, "s",
           "relaxation time tau of the applied porosity towards the target: eps += (target - "
           "eps)(1 - exp(-dt/tau)); 0 = none");
  s.number("porosity.maxRate", 2.0, 1e-6, 1e6, "1/s",
           "limit of |d eps/dt| of the applied porosity (many particles entering a cell in one "
           "step: the paper's failure mode)");
  s.choice("turbulence.model", "laminar", turbulenceModelNames(), "turbulence closure");
  s.number("turbulence.kappa", 0.41, 0.1, 1.0, "-", "von Karman constant");
  s.number("turbulence.mixingLengthDelta", 0.0, 0.0, 1e4, "m",
           "outer length scale delta of l = kappa y sqrt(1 - y/delta); 0 = largest wall distance");
  s.number("turbulence.cmu", 0.09, 0.01, 1.0, "-",
           "C_mu: k-epsilon nu_t = C_mu k^2/eps; mixing length k = nu_t |S| / sqrt(C_mu)");
  s.number("turbulence.c1", 1.44, 0.5, 3.0, "-",
           "C1 of the k-epsilon eps equation (production; Launder & Spalding 1974)");
  s.number("turbulence.c2", 1.92, 0.5, 3.0, "-",
           "C2 of the k-epsilon eps equation (destruction; Launder & Spalding 1974)");
  s.number("turbulence.sigmaK", 1.0, 0.1, 10.0, "-", "turbulent Prandtl number sigma_k of k");
  s.number("turbulence.sigmaEpsilon", 1.3, 0.1, 10.0, "-",
           "turbulent Prandtl number sigma_eps of eps");
  s.number("turbulence.inletIntensity", 0.05, 0.0, 1.0, "-",
           "k-epsilon inlet turbulence intensity I: k_in = 1.5 (I U_bulk)^2");
  s.number("turbulence.inletLengthScale", 0.0, 0.0, 1e4, "m",
           "k-epsilon inlet length scale l: eps_in = C_mu^0.75 k_in^1.5 / l; 0 = 0.07 x depth "
           "(extent along inlet.profileAxis)");
  s.number("turbulence.relaxation", 0.7, 0.01, 1.0, "-",
           "under-relaxation of k and eps in steady SIMPLE(C) (transient: none)");

  config::Schema probe;
  probe.string("name", std::nullopt, "probe name (e.g. ADV '030-080')");
  probe.vector3("position", std::nullopt, -1e6, 1e6, "m", "probe position");
  s.list("probes", probe, 0, 10000, "velocity/pressure probes (trilinear), recorded every step");

  config::Schema box;
  box.vector3("min", std::nullopt, -1e6, 1e6, "m", "lower corner");
  box.vector3("max", std::nullopt, -1e6, 1e6, "m", "upper corner");
  s.list("obstacles.boxes", box, 0, 10000,
         "solid axis-aligned boxes (cell centre inside = blocked)");

  config::Schema prism;
  prism.number("xMin", std::nullopt, -1e6, 1e6, "m", "start of the extrusion along x");
  prism.number("xMax", std::nullopt, -1e6, 1e6, "m", "end of the extrusion along x");
  prism.number("rampUpstream", 0.0, 0.0, 1e6, "m",
               "section scaled about (y, z) = (0, 0) from 0 at xMin to 1 over this length");
  prism.number("rampDownstream", 0.0, 0.0, 1e6, "m",
               "section scaled from 1 to 0 at xMax over this length");
  prism.numberList("yz", std::nullopt, -1e6, 1e6, 6, 6, "m",
                   "triangle corners y1, z1, y2, z2, y3, z3 of the cross-section");
  s.list("obstacles.prisms", prism, 0, 10000,
         "solid triangle prisms extruded along x (the rigid core of a slope)");

  config::Schema zone;
  zone.vector3("min", std::nullopt, -1e6, 1e6, "m", "lower corner");
  zone.vector3("max", std::nullopt, -1e6, 1e6, "m", "upper corner");
  zone.number("porosity", std::nullopt, 0.01, 1.0, "-", "porosity of the block");
  zone.number("grainDiameter", std::nullopt, 1e-7, 10.0, "m", "grain diameter of Ergun's law");
  s.list("porousZones", zone, 0, 10000, "fixed porous blocks with Ergun (1952) resistance");
}

CfdSettings readCfdSettings(const config::Config& c) {
  CfdSettings s;
  s.density = c.number("fluid.density");
  s.viscosity = c.number("fluid.viscosity");
  s.gravity = toVec(c.vector3("gravity"));
  for (int f = 0; f < 6; ++f) {
    const std::string b = std::string("boundary.") + kFaces[f];
    auto& bc = s.boundary[static_cast<std::size_t>(f)];
    bc.type = boundaryType(c.string(b + ".type"));
    bc.wallVelocity = toVec(c.vector3(b + ".velocity"));
    bc.pressure = c.number(b + ".pressure");
    bc.roughness = c.number(b + ".roughness");
    bc.backflowTotalPressure = c.string(b + ".backflow") == "total-pressure";
  }
  s.inlet.bulkVelocity = c.number("inlet.velocity");
  const std::string prof = c.string("inlet.profile");
  s.inlet.profile = prof == "power"       ? InletProfile::PowerLaw
                    : prof == "log"       ? InletProfile::LogLaw
                    : prof == "parabolic" ? InletProfile::Parabolic
                                          : InletProfile::Uniform;
  const std::string ax = c.string("inlet.profileAxis");
  s.inlet.profileAxis = ax == "x" ? 0 : ax == "y" ? 1 : 2;
  s.inlet.powerExponent = c.number("inlet.powerExponent");
  s.inlet.roughness = c.number("inlet.roughness");
  for (int f = 0; f < 6; ++f)
    if (s.boundary[static_cast<std::size_t>(f)].type == BoundaryType::Inlet &&
        f / 2 == s.inlet.profileAxis && s.inlet.profile != InletProfile::Uniform)
      throw configError(c.where("inlet.profileAxis") + ": key 'inlet.profileAxis' = '" + ax +
                        "' is the normal of the inlet face " + kFaces[f] +
                        "; expected an axis along the inlet face");
  s.convectionScheme = c.string("scheme.convection");
  s.simplec = c.string("solver.algorithm") == "simplec";
  s.pressureSolver = c.string("solver.pressure");
  s.pressureRelTol = c.number("solver.pressureRelTol");
  s.pressureMaxIter = static_cast<int>(c.integer("solver.pressureMaxIter"));
  s.momentumSweeps = static_cast<int>(c.integer("solver.momentumSweeps"));
  s.velocityRelaxation = c.number("relaxation.velocity");
  s.pressureRelaxation = c.number("relaxation.pressure");
  s.transientVelocityRelaxation = c.number("relaxation.transientVelocity");
  if (s.simplec && s.velocityRelaxation >= 1.0)
    throw configError(c.where("relaxation.velocity") +
                      ": key 'relaxation.velocity' = 1 with SIMPLEC: expected < 1 (steady "
                      "SIMPLEC needs a_P/alpha - sum a_nb > 0)");
  s.steadyMaxIterations = static_cast<int>(c.integer("steady.maxIterations"));
  s.steadyTolerance = c.number("steady.tolerance");
  s.steadyPseudoCourant = c.number("steady.pseudoCourant");
  s.transientMaxOuter = static_cast<int>(c.integer("transient.maxOuterIterations"));
  s.transientTolerance = c.number("transient.tolerance");
  s.divergenceLimit = c.number("divergenceLimit");
  s.speedLimit = c.number("speedLimit");
  s.courant = c.number("timeStep.courant");
  s.viscousNumber = c.number("timeStep.viscousNumber");
  s.maxTimeStep = c.number("timeStep.max");
  s.minPorosity = c.number("porosity.min");
  s.porosityRelaxationTime = c.number("porosity.relaxationTime");
  s.maxPorosityRate = c.number("porosity.maxRate");
  s.turbulenceModel = c.string("turbulence.model");
  s.kappa = c.number("turbulence.kappa");
  s.mixingLengthDelta = c.number("turbulence.mixingLengthDelta");
  s.cmu = c.number("turbulence.cmu");
  s.keC1 = c.number("turbulence.c1");
  s.keC2 = c.number("turbulence.c2");
  s.keSigmaK = c.number("turbulence.sigmaK");
  s.keSigmaEps = c.number("turbulence.sigmaEpsilon");
  s.inletTurbulenceIntensity = c.number("turbulence.inletIntensity");
  s.inletTurbulenceLength = c.number("turbulence.inletLengthScale");
  s.turbulenceRelaxation = c.number("turbulence.relaxation");
  for (const auto& it : c.listItems("probes"))
    s.probes.push_back(
        {config::itemString(it, "name"), toVec(config::itemVector3(it, "position"))});
  for (const auto& it : c.listItems("obstacles.boxes"))
    s.boxes.push_back(
        {toVec(config::itemVector3(it, "min")), toVec(config::itemVector3(it, "max"))});
  for (const auto& it : c.listItems("obstacles.prisms")) {
    ObstaclePrism p;
    p.xMin = config::itemNumber(it, "xMin");
    p.xMax = config::itemNumber(it, "xMax");
    const YAML::Node yz = it["yz"];
    if (!yz || !yz.IsSequence() || yz.size() != 6)
      throw configError(c.where("obstacles.prisms") +
                        ": obstacles.prisms[].yz must be 6 numbers y1, z1, y2, z2, y3, z3 (m)");
    const std::vector<double> v = config::itemNumberList(it, "yz");  // read as validated
    for (std::size_t k = 0; k < 3; ++k) p.yz[k] = {v[2 * k], v[2 * k + 1]};
    p.rampUpstream = it["rampUpstream"] ? config::itemNumber(it, "rampUpstream") : 0.0;
    p.rampDownstream = it["rampDownstream"] ? config::itemNumber(it, "rampDownstream") : 0.0;
    if (p.xMax <= p.xMin || p.rampUpstream + p.rampDownstream > p.xMax - p.xMin + 1e-12)
      throw configError(fmt() << c.where("obstacles.prisms") << ": obstacles.prisms[] xMin "
                              << p.xMin << " m, xMax " << p.xMax << " m, rampUpstream "
                              << p.rampUpstream << " m, rampDownstream " << p.rampDownstream
                              << " m: expected xMax > xMin and the ramps no longer than the prism");
    s.prisms.push_back(p);
  }
  for (const auto& it : c.listItems("porousZones")) {
    PorousZone z;
    z.min = toVec(config::itemVector3(it, "min"));
    z.max = toVec(config::itemVector3(it, "max"));
    z.porosity = optNumber(it, "porosity", 0.4);
    z.grainDiameter = optNumber(it, "grainDiameter", 0.01);
    s.porousZones.push_back(z);
  }
  return s;
}

}  // namespace armorflow::cfd
