#pragma once
// Plain settings of the CFD engine (filled from the "cfd." config section by readCfdSettings, or
// directly by tests). Units SI throughout; see docs/cfd.md for the meaning of every field.
#include <algorithm>
#include <array>
#include <string>
#include <vector>

#include "armorflow/common/GridSpec.hpp"

namespace armorflow::cfd {

// Boundary condition kinds on the six faces of the block.
enum class BoundaryType {
  Wall,      // no-slip, optionally moving tangentially (lid) and rough (wall functions)
  Inlet,     // prescribed normal velocity: bulk velocity (run time) x profile
  Outlet,    // fixed dynamic pressure, zero-gradient velocity
  Outflow,   // zero-gradient velocity scaled to the inflow (no pressure level)
  FreeSlip,  // zero normal velocity, zero shear (rigid-lid water surface)
  Symmetry,  // same discrete treatment as FreeSlip
};

enum class InletProfile { Uniform, PowerLaw, LogLaw, Parabolic };

struct BoundarySpec {
  BoundaryType type = BoundaryType::Wall;
  Vec3 wallVelocity{0.0, 0.0, 0.0};  // m/s, tangential velocity of a moving wall
  double pressure = 0.0;             // Pa, dynamic pressure p_d of an Outlet
  double roughness = 0.0;            // m, equivalent sand roughness ks (wall functions)
  // Inflow through an Outlet (backflow): true = the outlet pressure is a total pressure for the
  // inflowing faces, p_face = p - rho u_n^2 / 2 (fluid drawn in from rest; OpenFOAM's totalPressure
  // with pressureInletOutletVelocity), which bounds the inflow; false = the plain fixed pressure
  // with zero-gradient velocity, through which a recirculation reaching the outlet can run away.
  bool backflowTotalPressure = true;
};

// Face order: 0 x-, 1 x+, 2 y-, 3 y+, 4 z-, 5 z+.
enum Face : int { XMin = 0, XMax = 1, YMin = 2, YMax = 3, ZMin = 4, ZMax = 5 };

struct InletSpec {
  double bulkVelocity = 0.0;  // m/s, mean normal velocity over the inlet face (0 = stopped)
  InletProfile profile = InletProfile::Uniform;
  int profileAxis = 2;  // 0/1/2: coordinate along which the profile varies (wall at its minimum)
  double powerExponent = 1.0 / 7.0;  // power-law profile u ~ y^n
  double roughness = 0.0;  // m, ks for the log-law profile (z0 = ks/30); 0 -> 1e-3 * depth
};

struct Probe {
  std::string name;
  Vec3 position{0.0, 0.0, 0.0};  // m
};

// Axis-aligned solid box.
struct ObstacleBox {
  Vec3 min{0.0, 0.0, 0.0}, max{0.0, 0.0, 0.0};  // m
};
// A triangle in the (y, z) plane extruded along x from xMin to xMax (the rigid core of a slope).
// Ramps: over rampUpstream from xMin (rampDownstream up to xMax) the section is scaled about
// (y, z) = (0, 0), the wall-bottom corner, linearly from 0 to 1, as the DEM revetment builder's
// ramps (docs/revetment.md), so the flow section narrows and widens along the reach.
struct ObstaclePrism {
  double xMin = 0.0, xMax = 0.0;                    // m
  std::array<std::array<double, 2>, 3> yz{};        // m, the three corners (y, z)
  double rampUpstream = 0.0, rampDownstream = 0.0;  // m
  // Section scale at x: 0 outside [xMin, xMax], rising/falling linearly over the ramps, else 1.
  double scaleAt(double x) const {
    if (x < xMin || x > xMax) return 0.0;
    double s = 1.0;
    if (rampUpstream > 0.0) s = std::min(s, (x - xMin) / rampUpstream);
    if (rampDownstream > 0.0) s = std::min(s, (xMax - x) / rampDownstream);
    return s;
  }
};
// A fixed porous block with Darcy-Forchheimer (Ergun) resistance.
struct PorousZone {
  Vec3 min{0.0, 0.0, 0.0}, max{0.0, 0.0, 0.0};  // m
  double porosity = 0.4;                        // -
  double grainDiameter = 0.01;                  // m
};

struct CfdSettings {
  // Fluid.
  double density = 1000.0;        // kg/m^3
  double viscosity = 1e-3;        // Pa s (dynamic)
  Vec3 gravity{0.0, 0.0, -9.81};  // m/s^2; absorbed into the dynamic pressure p_d = p - rho g.x

  std::array<BoundarySpec, 6> boundary{};
  InletSpec inlet{};

  // Numerics.
  std::string convectionScheme = "quick";    // registry: ConvectionSchemes.hpp
  std::string pressureSolver = "mgcg";       // registry: PressureSolver.hpp
  std::string turbulenceModel = "laminar";   // registry: TurbulenceModel.hpp
  bool simplec = true;                       // SIMPLEC (consistent) or plain SIMPLE
  double velocityRelaxation = 0.9;           // - (steady SIMPLE(C))
  double pressureRelaxation = 1.0;           // - (1 for SIMPLEC; ~0.3 for SIMPLE)
  double transientVelocityRelaxation = 1.0;  // - (outer iterations of a time step)
  int momentumSweeps = 2;                    // red-black Gauss-Seidel sweeps per momentum solve
  double pressureRelTol = 0.05;              // - L2 reduction of the pressure-correction residual
  int pressureMaxIter = 200;                 // iterations of the pressure solver
  int steadyMaxIterations = 20000;
  double steadyTolerance = 1e-6;  // normalised residual (docs/cfd.md)
  // Pseudo-time term of steady SIMPLE (V eps u_ref / (C h_min) on the diagonal and u_prev on the
  // right): keeps the start from rest well conditioned; vanishes at convergence. 0 = off.
  double steadyPseudoCourant = 50.0;
  int transientMaxOuter = 30;        // outer iterations per time step
  double transientTolerance = 1e-5;  // normalised residual ending the outer loop
  double divergenceLimit = 1e8;      // residual growth factor treated as divergence
  // A face velocity above speedLimit x the reference speed (the largest |inlet bulk velocity| so
  // far, the wall speeds) is a numerical error; 0 = no check (or no reference speed yet).
  double speedLimit = 10.0;
  double courant = 0.5;        // - for stableTimeStep()
  double viscousNumber = 0.5;  // - nu dt sum(1/h^2) limit for stableTimeStep()
  double maxTimeStep = 1.0;    // s, upper bound of stableTimeStep()

  // Porosity safety.
  double minPorosity = 0.1;  // - values below are clamped (counted warning)
  // The applied porosity follows the target with a relaxation time and a rate limit (both
  // independent of dt): eps += clamp((target - eps)(1 - exp(-dt/tau)), +-maxRate dt).
  double porosityRelaxationTime = 0.0;  // s, tau (0 = follow the target at once)
  double maxPorosityRate = 2.0;         // 1/s, limit of |d eps/dt|

  // Turbulence.
  double kappa = 0.41;             // von Karman constant
  double mixingLengthDelta = 0.0;  // m, outer length scale; 0 -> largest wall distance
  double cmu = 0.09;
  // Standard k-epsilon (Launder & Spalding 1974); C_mu is cmu above.
  double keC1 = 1.44;
  double keC2 = 1.92;
  double keSigmaK = 1.0;
  double keSigmaEps = 1.3;
  double inletTurbulenceIntensity = 0.05;  // -, k_in = 1.5 (I U_bulk)^2
  double inletTurbulenceLength = 0.0;      // m, eps_in = C_mu^0.75 k^1.5 / l; 0 -> 0.07 depth
  double turbulenceRelaxation = 0.7;       // -, under-relaxation of k and eps in steady SIMPLE

  std::vector<Probe> probes;
  std::vector<ObstacleBox> boxes;
  std::vector<ObstaclePrism> prisms;
  std::vector<PorousZone> porousZones;
};

const char* toString(BoundaryType t);
const char* faceName(int face);

}  // namespace armorflow::cfd
