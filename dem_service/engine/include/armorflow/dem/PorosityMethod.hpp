#pragma once
// Porosity methods: how a body's balls deposit solid volume into the cells of the CFD grid.
// One checked-in registry table (porosityMethods()): name, factory, one-line description. An
// unknown name fails with the list of valid names.
//
//   centre  Whole (owned) ball volume to the cell holding the ball centre (PFC3D CCFD coarse
//           grid; seed paper §3.1). Exact total, O(1) per ball, jumps when a centre crosses a face.
//   exact   Analytic ball ∩ cell volume (PorosityGeometry.hpp) of every ball, scaled by the ball's
//           owned-volume fraction so that a clump's total is its union volume; the overlap removal
//           is spread over the ball rather than placed where it is.
//   volume  Analytic ball ∩ cell volume minus the parts shared with lower-indexed balls of the same
//           body, located per cell by line sampling; overlaps counted once where they are.
#include <Eigen/Core>
#include <cstddef>
#include <memory>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "armorflow/common/GridSpec.hpp"
#include "armorflow/dem/Porosity.hpp"

namespace armorflow::dem {

// One ball's solid volume in one cell.
struct BallCellVolume {
  std::size_t ball;
  std::size_t cell;
  double volume;  // m³
};

// What a method sees: the grid, all balls, the owned volumes, and the settings.
struct PorosityDepositContext {
  const GridSpec& grid;
  const PorosityBalls& balls;
  std::span<const double> ownedVolume;  // m³ per ball (PorosityBalls::ballVolume or computed)
  const PorositySettings& settings;
};

class PorosityMethod {
 public:
  virtual ~PorosityMethod() = default;
  virtual std::string_view name() const = 0;
  // Whether deposit() reads ctx.ownedVolume (else it is not computed).
  virtual bool needsOwnedVolume() const = 0;
  // Deposits the balls of one body (ascending ball indices) into `out`; returns the solid volume
  // of those balls that lies outside the grid (m³). Must be thread-safe (const, no shared state).
  virtual double deposit(const PorosityDepositContext& ctx, std::span<const std::size_t> bodyBalls,
                         std::vector<BallCellVolume>& out) const = 0;
};

struct PorosityMethodEntry {
  std::string_view name;
  std::unique_ptr<PorosityMethod> (*factory)();
  std::string_view description;
};

// The registry table.
std::span<const PorosityMethodEntry> porosityMethods();
// Comma-separated names, for messages and config choices.
std::vector<std::string> porosityMethodNames();
// Throws armorflow::Error(ExitCode::Config) naming the valid methods if `name` is unknown.
std::unique_ptr<PorosityMethod> makePorosityMethod(std::string_view name);

}  // namespace armorflow::dem
