#pragma once
// Turbulence closures (eddy viscosity) of the CFD engine, selectable by name.
//   laminar        nu_t = 0
//   mixing-length  Prandtl (1925): nu_t = l^2 |S|, l = kappa y sqrt(1 - y/delta) (Nezu & Rodi 1986
//                  form, which gives the log law over the depth of an open channel); k = nu_t |S| /
//                  sqrt(C_mu) (local equilibrium). With rough-wall functions (Nikuradse z0 =
//                  ks/30).
// The models are stateless kernels over per-cell inputs; the solver gathers the inputs.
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
};

class TurbulenceModel {
 public:
  virtual ~TurbulenceModel() = default;
  virtual const char* name() const = 0;
  virtual bool usesWallFunctions() const = 0;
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

}  // namespace armorflow::cfd
