#include "armorflow/cfd/TurbulenceModel.hpp"

#include <algorithm>

#include <cmath>
#include "Parallel.hpp"

#include "armorflow/common/Error.hpp"

namespace armorflow::cfd {

double mixingLength(double y, double kappa, double delta) {
  return kappa * y * std::sqrt(std::max(0.0, 1.0 - y / delta));
}

double wallFrictionVelocity(double speed, double y, double ks, double nu, double kappa) {
  if (speed <= 0.0) return 0.0;
  if (ks > 0.0) {
    const double z0 = ks / 30.0;
    const double l = std::log(std::max(y / z0, 1.0 + 1e-6));
    return kappa * speed / l;
  }
  // Smooth wall: solve u/u* = ln(E y u*/nu)/kappa by fixed-point iteration.
  const double E = 9.8;
  double us = std::sqrt(nu * speed / y);  // laminar guess
  if (us * y / nu < 11.0) return us;
  for (int it = 0; it < 30; ++it) us = kappa * speed / std::log(E * y * us / nu);
  return us;
}

double kEpsilonEddyViscosity(double k, double eps, double cmu) {
  return cmu * k * k / std::max(eps, kKEpsilonMinEps);
}

KEpsilonPair inletTurbulence(double U, double intensity, double length, double cmu) {
  const double iu = intensity * U;
  KEpsilonPair r;
  r.k = std::max(1.5 * iu * iu, kKEpsilonMinK);
  r.eps = length > 0.0
              ? std::max(std::pow(cmu, 0.75) * std::pow(r.k, 1.5) / length, kKEpsilonMinEps)
              : kKEpsilonMinEps;
  return r;
}

double wallDissipation(double k, double y, double cmu, double kappa) {
  return std::pow(cmu, 0.75) * std::pow(std::max(k, 0.0), 1.5) / (kappa * y);
}

double wallProduction(double tauOverRho, double k, double y, double cmu, double kappa) {
  return tauOverRho * std::pow(cmu, 0.25) * std::sqrt(std::max(k, 0.0)) / (kappa * y);
}

KEpsilonPair porousTurbulenceLimit(double phi, double ud, double d) {
  KEpsilonPair r;
  if (phi >= 1.0 || d <= 0.0 || !(ud > 0.0)) return r;
  const double s = 1.0 - phi;
  r.k = 3.7 * s * std::pow(phi, 1.5) * ud * ud;
  r.eps = 39.0 * phi * phi * std::pow(s, 2.5) * ud * ud * ud / d;
  return r;
}

namespace {

class Laminar final : public TurbulenceModel {
 public:
  const char* name() const override { return "laminar"; }
  bool usesWallFunctions() const override { return false; }
  void update(const TurbulenceInputs&, std::vector<double>& nut,
              std::vector<double>& k) const override {
    std::fill(nut.begin(), nut.end(), 0.0);
    std::fill(k.begin(), k.end(), 0.0);
  }
};

class MixingLength final : public TurbulenceModel {
 public:
  const char* name() const override { return "mixing-length"; }
  bool usesWallFunctions() const override { return true; }
  void update(const TurbulenceInputs& in, std::vector<double>& nut,
              std::vector<double>& k) const override {
    const auto& S = *in.strainRate;
    const auto& y = *in.wallDistance;
    const double sc = 1.0 / std::sqrt(in.cmu);
#pragma omp parallel for schedule(static) if (detail::parallelWorth(S.size()))
    for (std::size_t c = 0; c < S.size(); ++c) {
      const double l = mixingLength(y[c], in.kappa, in.delta);
      nut[c] = l * l * S[c];
      k[c] = nut[c] * S[c] * sc;
    }
  }
};

// Standard k-epsilon: the solver transports k and eps (FlowSolver.cpp, solveKEpsilon); this
// kernel turns them into the eddy viscosity.
class KEpsilon final : public TurbulenceModel {
 public:
  const char* name() const override { return "k-epsilon"; }
  bool usesWallFunctions() const override { return true; }
  bool solvesTransport() const override { return true; }
  void update(const TurbulenceInputs& in, std::vector<double>& nut,
              std::vector<double>& k) const override {
    const auto& e = *in.dissipation;
#pragma omp parallel for schedule(static) if (detail::parallelWorth(k.size()))
    for (std::size_t c = 0; c < k.size(); ++c) nut[c] = kEpsilonEddyViscosity(k[c], e[c], in.cmu);
  }
};

const std::vector<TurbulenceModelEntry> kModels = {
    {"laminar", [] { return std::unique_ptr<TurbulenceModel>(new Laminar()); },
     "no turbulence model (nu_t = 0)"},
    {"mixing-length", [] { return std::unique_ptr<TurbulenceModel>(new MixingLength()); },
     "Prandtl mixing length l = kappa y sqrt(1 - y/delta) with rough-wall functions"},
    {"k-epsilon", [] { return std::unique_ptr<TurbulenceModel>(new KEpsilon()); },
     "standard k-epsilon (Launder & Spalding 1974), rough-wall functions, Nakayama & Kuwahara "
     "(1999) porous sources"},
};

}  // namespace

const std::vector<TurbulenceModelEntry>& turbulenceModelRegistry() { return kModels; }

std::vector<std::string> turbulenceModelNames() {
  std::vector<std::string> n;
  for (const auto& m : kModels) n.emplace_back(m.name);
  return n;
}

std::unique_ptr<TurbulenceModel> makeTurbulenceModel(const std::string& name) {
  std::string valid;
  for (const auto& m : kModels) {
    if (name == m.name) return m.make();
    valid += (valid.empty() ? "" : ", ") + std::string(m.name);
  }
  throw configError("unknown turbulence model '" + name + "'; valid: " + valid);
}

}  // namespace armorflow::cfd
