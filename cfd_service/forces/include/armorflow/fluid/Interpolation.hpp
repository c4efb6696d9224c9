#pragma once
// Transfer between cell-centred grid values and particle positions. The same stencil is used in
// both directions (fluid → particle interpolation, particle → fluid force distribution), and it
// must match the porosity method so that a particle "sees" the cells it is counted in:
//  - Centre: the cell containing the particle centre (the "centre" porosity method);
//  - Trilinear: the 8 cell centres around the particle, trilinear weights (the "exact"/smoothed
//    porosity methods). Within half a cell of the grid boundary the stencil is clamped to the
//    boundary cells (constant extrapolation), so the weights always sum to 1.
#include <array>
#include <cstddef>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "armorflow/common/GridSpec.hpp"

namespace armorflow::fluid {

enum class InterpolationMethod { Centre, Trilinear };

std::string_view toString(InterpolationMethod method);
// "centre" or "trilinear"; anything else throws armorflow::Error(Config) listing both.
InterpolationMethod interpolationMethodFromString(std::string_view name);

// The stencil matching a porosity method of the DEM engine (dem/PorosityMethod.hpp): "centre" →
// Centre; "exact", "volume" → Trilinear (a smoothed kernel); anything else throws
// armorflow::Error(Config) naming the method.
InterpolationMethod interpolationForPorosityMethod(std::string_view porosityMethod);

// Up to 8 (cell, weight) pairs; cells may repeat where the stencil is clamped.
struct Stencil {
  std::array<std::size_t, 8> cell{};
  std::array<double, 8> weight{};
  int size = 0;
};

// The stencil at p, or nothing if p is outside the grid.
std::optional<Stencil> stencilAt(const GridSpec& grid, const Vec3& p, InterpolationMethod method);

template <class T>
T interpolate(const Stencil& s, const std::vector<T>& cellValues) {
  T sum = s.weight[0] * cellValues[s.cell[0]];
  for (int n = 1; n < s.size; ++n)
    sum += s.weight[static_cast<std::size_t>(n)] * cellValues[s.cell[static_cast<std::size_t>(n)]];
  return sum;
}

}  // namespace armorflow::fluid
