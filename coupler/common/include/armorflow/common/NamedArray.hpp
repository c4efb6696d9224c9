#pragma once
#include <cstdint>
#include <string>
#include <vector>

namespace armorflow {
// A named array with its unit and where it lives, for output ("cell", "particle", "ball",
// "probe"). Float64 values, or uint64 ids (then `values` is empty).
struct NamedArray {
  std::string name;
  std::string unit;
  std::string location;
  std::vector<std::uint64_t> shape;  // {n} or {n, cols}
  std::vector<double> values;
  std::vector<std::uint64_t> ids;
};
}  // namespace armorflow
