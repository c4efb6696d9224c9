#include "armorflow/cfd/ConvectionScheme.hpp"

#include <cmath>

#include "armorflow/common/Error.hpp"

namespace armorflow::cfd {
namespace {

double linearUpwind(double uu, double u, double) { return 1.5 * u - 0.5 * uu; }
double quick(double uu, double u, double d) { return 0.75 * u + 0.375 * d - 0.125 * uu; }
double central(double, double u, double d) { return 0.5 * (u + d); }
double vanLeer(double uu, double u, double d) {
  const double den = d - u;
  if (std::abs(den) < 1e-300) return u;
  const double r = (u - uu) / den;
  const double psi = (r + std::abs(r)) / (1.0 + std::abs(r));
  return u + 0.5 * psi * den;
}

const std::vector<ConvectionScheme> kSchemes = {
    {"upwind", nullptr, "first-order upwind"},
    {"linear-upwind", &linearUpwind, "second-order upwind 3/2 phi_U - 1/2 phi_UU (deferred)"},
    {"quick", &quick, "QUICK, Leonard (1979), third order on uniform grids (deferred)"},
    {"central", &central, "second-order central, unbounded (deferred)"},
    {"van-leer", &vanLeer, "TVD with the van Leer (1974) limiter (deferred)"},
};

}  // namespace

const std::vector<ConvectionScheme>& convectionSchemeRegistry() { return kSchemes; }

std::vector<std::string> convectionSchemeNames() {
  std::vector<std::string> n;
  for (const auto& s : kSchemes) n.emplace_back(s.name);
  return n;
}

const ConvectionScheme& findConvectionScheme(const std::string& name) {
  std::string valid;
  for (const auto& s : kSchemes) {
    if (name == s.name) return s;
    valid += (valid.empty() ? "" : ", ") + std::string(s.name);
  }
  throw configError("unknown convection scheme '" + name + "'; valid: " + valid);
}

}  // namespace armorflow::cfd
