#pragma once
// The fluid state the force laws need, as cell-centred values on the CFD grid. Filled by the CFD
// service from its live solution (two-way coupling) or by the DEM service from an imposed flow
// (frozen-flow stage); this library does not depend on the CFD solver.
#include <vector>

#include "armorflow/common/GridSpec.hpp"

namespace armorflow::fluid {

struct FlowField {
  GridSpec grid;
  double density = 1000.0;  // kg/m³
  double viscosity = 1e-3;  // Pa·s (dynamic)
  // Interstitial (physical) fluid velocity u, m/s, one per cell (required). The superficial
  // velocity is ε u.
  std::vector<Vec3> velocity;
  // DYNAMIC pressure p_d = p − ρ g·x, Pa (not kinematic p/ρ); optional, per cell. Used only when
  // pressureGradient is empty: its gradient is then taken by central differences.
  std::vector<double> pressure;
  // ∇p_d, Pa/m, per cell; optional (preferred over differencing `pressure`).
  std::vector<Vec3> pressureGradient;
  // Fluid volume fraction ε in [0, 1], per cell; empty means ε = 1 everywhere.
  std::vector<double> porosity;
  // Turbulent kinetic energy k, m²/s², per cell; optional (needed by turbulent_dispersion).
  std::vector<double> k;
  // Its dissipation rate ε, m²/s³, per cell; optional (needed by turbulent_dispersion's
  // admittance).
  std::vector<double> epsilon;
  // Velocity at the previous fluid step and that step's length (s), for ∂u/∂t in Du/Dt;
  // optional (without them Du/Dt is the convective part only).
  std::vector<Vec3> velocityOld;
  double dtOld = 0.0;
  Vec3 gravity{0.0, 0.0, -9.81};  // m/s²
};

}  // namespace armorflow::fluid
