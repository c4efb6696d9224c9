#include "armorflow/fluid/Interpolation.hpp"

#include <algorithm>
#include <cmath>

#include "armorflow/common/Error.hpp"

namespace armorflow::fluid {

std::string_view toString(InterpolationMethod method) {
  switch (method) {
    case InterpolationMethod::Centre:
      return "centre";
    case InterpolationMethod::Trilinear:
      return "trilinear";
  }
  return "?";
}

InterpolationMethod interpolationMethodFromString(std::string_view name) {
  if (name == "centre") return InterpolationMethod::Centre;
  if (name == "trilinear") return InterpolationMethod::Trilinear;
  throw configError("unknown interpolation method '" + std::string(name) +
                    "'; valid: centre, trilinear");
}

InterpolationMethod interpolationForPorosityMethod(std::string_view porosityMethod) {
  if (porosityMethod == "centre") return InterpolationMethod::Centre;
  if (porosityMethod == "exact" || porosityMethod == "volume")
    return InterpolationMethod::Trilinear;
  throw configError("no force interpolation matches porosity method '" +
                    std::string(porosityMethod) + "' (known: centre, exact, volume)");
}

std::optional<Stencil> stencilAt(const GridSpec& grid, const Vec3& p, InterpolationMethod method) {
  const auto cell = grid.cellOf(p);
  if (!cell) return std::nullopt;
  Stencil s;
  if (method == InterpolationMethod::Centre) {
    s.cell[0] = grid.index((*cell)[0], (*cell)[1], (*cell)[2]);
    s.weight[0] = 1.0;
    s.size = 1;
    return s;
  }
  // Position in cell-centre index space: centre of cell i is at i.
  std::array<int, 3> lo{}, hi{};
  std::array<double, 3> f{};
  for (int d = 0; d < 3; ++d) {
    const auto du = static_cast<std::size_t>(d);
    const double x = (p[d] - grid.origin[d]) / grid.spacing[d] - 0.5;
    const int i0 = static_cast<int>(std::floor(x));
    f[du] = x - i0;
    lo[du] = std::clamp(i0, 0, grid.counts[du] - 1);
    hi[du] = std::clamp(i0 + 1, 0, grid.counts[du] - 1);
  }
  for (int c = 0; c < 8; ++c) {
    const bool bx = c & 1, by = c & 2, bz = c & 4;
    const auto cu = static_cast<std::size_t>(c);
    s.cell[cu] = grid.index(bx ? hi[0] : lo[0], by ? hi[1] : lo[1], bz ? hi[2] : lo[2]);
    s.weight[cu] = (bx ? f[0] : 1.0 - f[0]) * (by ? f[1] : 1.0 - f[1]) * (bz ? f[2] : 1.0 - f[2]);
  }
  s.size = 8;
  return s;
}

}  // namespace armorflow::fluid
