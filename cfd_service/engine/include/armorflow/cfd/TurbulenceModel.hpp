#pragma once
// Turbulence closures (eddy viscosity) of the CFD engine, selectable by name.
//   laminar        nu_t = 0
//   mixing-length  Prandtl (1925): nu_t = l^2 |S|, l = kappa y sqrt(1 - y/delta) (Nezu & Rodi 1986
//                  form, which gives the log law over the depth of an open channel); k = nu_t |S| /
//                  sqrt(C_mu) (local equilibrium). With rough-wall functions (Nikuradse z0 =
//                  ks/30).
//   k-epsilon      standard k-epsilon, Launder & Spalding (1974), Comput. Methods Appl. Mech. Eng.
//                  3:269-289: nu_t = C_mu k^2/eps, C_mu 0.09, C1 1.44, C2 1.92, sigma_k 1.0,
//                  sigma_eps 1.3; transport of k and eps on the cell centres (FlowSolver), rough
//                  wall functions (log law, z0 = ks/30, local equilibrium in the first cell) and
//                  the porous-medium sources of Nakayama & Kuwahara (1999), J. Fluids Eng.
//                  121:427-433 (eps_f eps_inf in the k equation, eps_f C2 eps_inf^2/k_inf in the
//                  eps equation; k_inf, eps_inf below).
// The models are stateless kernels over per-cell inputs; the solver gathers the inputs (and, for
// k-epsilon, owns and transports k and eps: solvesTransport()).
#include <memory>
#include <string>
#include <vector>

namespace armorflow::cfd {

struct TurbulenceInputs {
  const std::vector<double>* strainRate = nullptr;    // 1/s, |S| = sqrt(2 S_ij S_ij) per cell
  const std::vector<double>* wallDistance = nullptr;  // m, to the nearest no-slip wall per cell
  double kappa = 0.41;
  double delta = 1.0;  // m, outer length scale
  double cmu = 0.09;
  // Transported dissipation rate eps (m^2/s^3) per cell, for models with solvesTransport(); k is
  // then the transported field passed as the in/out argument of update().
  const std::vector<double>* dissipation = nullptr;
};

class TurbulenceModel {
 public:
  virtual ~TurbulenceModel() = default;
  virtual const char* name() const = 0;
  virtual bool usesWallFunctions() const = 0;
  // True when k and eps are transported by the solver (k-epsilon): update() then reads k (and
  // in.dissipation) and only fills nu_t.
  virtual bool solvesTransport() const { return false; }
  // Fills the eddy viscosity nu_t (m^2/s) and turbulent kinetic energy k (m^2/s^2) per cell.
  virtual void update(const TurbulenceInputs& in, std::vector<double>& nut,
                      std::vector<double>& k) const = 0;
};

struct TurbulenceModelEntry {
  const char* name;
  std::unique_ptr<TurbulenceModel> (*make)();
  const char* description;
};

const std::vector<TurbulenceModelEntry>& turbulenceModelRegistry();
std::unique_ptr<TurbulenceModel> makeTurbulenceModel(const std::string& name);
std::vector<std::string> turbulenceModelNames();

// Mixing length l = kappa y sqrt(max(0, 1 - y/delta)) (m).
double mixingLength(double wallDistance, double kappa, double delta);
// Friction velocity from the rough-wall log law u/u* = (1/kappa) ln(y/z0), z0 = ks/30 (m/s);
// for ks = 0 the smooth law u+ = (1/kappa) ln(E y+) (E = 9.8) with the viscous sublayer below
// y+ = 11.
double wallFrictionVelocity(double speed, double y, double ks, double nu, double kappa);

// ---- standard k-epsilon (Launder & Spalding 1974) kernels, plain values, SI units.
struct KEpsilonConstants {
  double cmu = 0.09, c1 = 1.44, c2 = 1.92, sigmaK = 1.0, sigmaEps = 1.3;
};
struct KEpsilonPair {
  double k = 0.0;    // m^2/s^2
  double eps = 0.0;  // m^2/s^3
};
// Floors that keep k and eps positive (m^2/s^2, m^2/s^3).
inline constexpr double kKEpsilonMinK = 1e-10;
inline constexpr double kKEpsilonMinEps = 1e-12;

// nu_t = C_mu k^2 / eps (m^2/s), eps floored at kKEpsilonMinEps.
double kEpsilonEddyViscosity(double k, double eps, double cmu);
// Inlet values from a turbulence intensity I (-) of the speed U (m/s) and a length scale l (m):
// k = 1.5 (I U)^2, eps = C_mu^(3/4) k^(3/2) / l (floored).
KEpsilonPair inletTurbulence(double U, double intensity, double length, double cmu);
// Local-equilibrium dissipation in the first cell of a wall (log layer):
// eps = C_mu^(3/4) k^(3/2) / (kappa y) (m^2/s^3).
double wallDissipation(double k, double y, double cmu, double kappa);
// Wall-function production in the first cell: P_k = (tau_w/rho) * dU/dy with the log-law
// gradient dU/dy = u*_k / (kappa y), u*_k = C_mu^(1/4) k^(1/2) (m^2/s^3). In equilibrium
// (P_k = eps) it gives k = u*^2 / sqrt(C_mu).
double wallProduction(double tauOverRho, double k, double y, double cmu, double kappa);
// Nakayama & Kuwahara (1999) fully developed turbulence in a porous medium, from the Darcian
// (superficial) speed U_D (m/s), porosity phi (-) and the grain size D (m):
// k_inf = 3.7 (1 - phi) phi^(3/2) U_D^2,  eps_inf = 39 phi^2 (1 - phi)^(5/2) U_D^3 / D.
// (Coefficients as transcribed in later citations of the paper; 0 for phi >= 1 or D <= 0.)
KEpsilonPair porousTurbulenceLimit(double porosity, double darcySpeed, double grainDiameter);

}  // namespace armorflow::cfd
