#pragma once
// The CFD engine: volume-averaged incompressible Navier-Stokes (seed paper eqs. 3-4) on a
// staggered (MAC) Cartesian grid, SIMPLE/SIMPLEC for steady states and SIMPLEC outer iterations
// per implicit time step for transients. See docs/cfd.md for equations, discretisation and
// boundary conditions. Velocities are interstitial (the paper's v; superficial = eps v), pressure
// is the dynamic pressure p_d = p - rho g.x (Pa), all cell-centred exports are ordered like
// GridSpec::index (i + nx (j + ny k)).
#include <array>
#include <cstdint>
#include <iosfwd>
#include <memory>
#include <string>
#include <vector>

#include "armorflow/cfd/CfdSettings.hpp"
#include "armorflow/common/GridSpec.hpp"
#include "armorflow/common/Log.hpp"

namespace armorflow::cfd {

struct StepReport {
  double time = 0.0;  // s, simulated time after the step
  double dt = 0.0;    // s
  int outerIterations = 0;
  int pressureIterations = 0;       // summed over the outer iterations
  double momentumResidual = 0.0;    // normalised, max over components (docs/cfd.md)
  double continuityResidual = 0.0;  // normalised
  bool converged = false;           // outer loop reached transientTolerance
};

struct SteadyReport {
  int iterations = 0;
  double momentumResidual = 0.0;
  double continuityResidual = 0.0;
  bool converged = false;
  long pressureIterations = 0;  // summed
  double wallSeconds = 0.0;
};

struct ProbeSample {
  std::string name;
  Vec3 position{0.0, 0.0, 0.0};  // m
  double time = 0.0;             // s
  Vec3 velocity{0.0, 0.0, 0.0};  // m/s, interstitial, trilinear on the staggered grids
  double pressure = 0.0;         // Pa, dynamic, trilinear on cell centres
  double k = 0.0;  // m^2/s^2, modelled turbulent kinetic energy, trilinear (0 when laminar)
};

class FlowSolver {
 public:
  FlowSolver(const CfdSettings& settings, const armorflow::GridSpec& grid);
  ~FlowSolver();
  FlowSolver(const FlowSolver&) = delete;
  FlowSolver& operator=(const FlowSolver&) = delete;

  // s: min of the Courant limit (settings.courant) and the viscous limit, <= maxTimeStep.
  double stableTimeStep() const;
  // What sets stableTimeStep(): the step, the limit ("courant", "inlet": the Courant limit at the
  // inlet's bulk speed, "viscous", "max": maxTimeStep), the cell that sets it (the fastest cell
  // or the one of the largest nu_eff; {-1, -1, -1} for "inlet", "max" and a uniform nu_eff) and
  // that cell's value (sum |u_d|/h_d in 1/s, or nu_eff in m^2/s).
  struct StepLimit {
    double dt = 0.0;
    std::string by;
    std::array<int, 3> cell{-1, -1, -1};
    double value = 0.0;
  };
  StepLimit stableTimeStepLimit() const;
  // m/s, bulk velocity of every Inlet face (flow schedule; 0 = flow stopped).
  void setInletVelocity(double U);
  double inletVelocity() const;

  // Per cell (GridSpec order): porosity (-) and solid velocity (m/s). Values below
  // settings.minPorosity are clamped (counted warning); the applied porosity follows the target
  // with relaxation and a per-step change limit (docs/cfd.md). Mask (obstacle) cells stay solid.
  void setPorosity(const std::vector<double>& eps, const std::vector<Vec3>& solidVelocity);
  // Per cell, m: grain diameter of the Ergun resistance (0 = no resistance in that cell).
  void setGrainDiameter(const std::vector<double>& d);
  // Per cell, m: diameter of the DEM particles in the cell (Sauter mean), used only by the porous
  // k-epsilon terms where no porous zone sets a grain diameter (no Ergun resistance: the
  // particles' drag enters through setParticleMomentumSource). 0 = no particles.
  void setParticleDiameter(const std::vector<double>& d);
  // Per cell, N: force on the fluid (minus the sum of the particle fluid forces in the cell).
  // beta (kg/s per cell, optional): the drag coefficients sum beta_p of the particles in the cell
  // (drag = beta_p (u - v)); then the momentum equation carries S - beta (u - u_start) with u
  // implicit (semi-implicit drag, Xiao & Sun 2011): the same source when the velocity does not
  // change over the step, stable at any beta dt / (rho eps V). Empty: the source is explicit.
  void setParticleMomentumSource(const std::vector<Vec3>& forceOnFluidPerCell,
                                 const std::vector<double>& beta = {});
  // N: total of the source as entered into the momentum equations (equals the given sum unless a
  // cell has no solvable face in a direction; that part is reported by droppedMomentumSource()).
  Vec3 appliedMomentumSource() const;
  Vec3 droppedMomentumSource() const;

  StepReport advance(double dt);
  SteadyReport solveSteady(int maxIter, double tol);

  double time() const;
  void setTime(double t);

  // Cell-centred exports (GridSpec order).
  std::vector<Vec3> velocity() const;                  // m/s, interstitial
  std::vector<double> pressure() const;                // Pa, dynamic p_d
  std::vector<double> porosity() const;                // -, applied (0 in solid cells)
  std::vector<Vec3> pressureGradient() const;          // Pa/m, grad p_d
  std::vector<double> turbulentKineticEnergy() const;  // m^2/s^2 (0 when laminar)
  std::vector<double> velocityFluctuation() const;     // m/s, sqrt(2k/3)
  std::vector<double> turbulentDissipation() const;    // m^2/s^3, eps of k-epsilon (0 otherwise)
  std::vector<double> eddyViscosity() const;           // m^2/s, nu_t of the last update
  std::vector<std::uint8_t> solidMask() const;         // 1 = blocked cell

  Vec3 velocityAt(const Vec3& x) const;                  // m/s
  double pressureAt(const Vec3& x) const;                // Pa
  double turbulentKineticEnergyAt(const Vec3& x) const;  // m^2/s^2, trilinear on cell centres
  // True when the turbulence model gives k (every model but laminar): probes then carry it.
  bool hasTurbulentKineticEnergy() const;
  bool hasTurbulentDissipation() const;  // k-epsilon: turbulentDissipation() is the model's eps
  // Face-normal velocity component d at face (i, j, k) of that component's staggered grid.
  double faceVelocity(int d, int i, int j, int k) const;

  std::vector<ProbeSample> sampleProbes() const;
  // Samples recorded after every advance() (and at the end of solveSteady()).
  const std::vector<ProbeSample>& probeHistory() const;
  // Recording on (default) or off (clears it): a service that sends sampleProbes() to its
  // coupler keeps no history, so a long run does not grow by a sample per step.
  void setProbeHistoryEnabled(bool on);

  // 1/s: max over fluid cells of |div(eps u) + d eps/dt| after the last iteration.
  double maxDivergence() const;
  long clampedPorosityCount() const;
  const Logger& logger() const;
  const CfdSettings& settings() const;
  const armorflow::GridSpec& grid() const;

  // Binary, versioned checkpoint; restore() requires the same grid.
  void save(std::ostream& out) const;
  void restore(std::istream& in);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace armorflow::cfd
