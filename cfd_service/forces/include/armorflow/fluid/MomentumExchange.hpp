#pragma once
// The reaction of the particle forces on the fluid, per cell.
//
// Decomposition (Zhou, Kuang, Chu & Yu 2010, J. Fluid Mech. 661:482–510, "model A"; CFDEMcoupling
// modelType "A"): the fluid momentum equation carries −ε ∇p_d itself, which already contains the
// reaction to the pressure-gradient force −V ∇p_d and (through the dynamic pressure) the buoyancy
// −ρ V g on the particles. The exchange term is therefore minus the sum of the remaining parts,
// exchangedForce(f) = drag + lift + added mass + history + turbulent (ParticleForce.hpp).
#include <cstddef>
#include <cstdint>
#include <vector>

#include "armorflow/common/GridSpec.hpp"
#include "armorflow/fluid/Interpolation.hpp"
#include "armorflow/fluid/ParticleForce.hpp"
#include "armorflow/fluid/ParticleState.hpp"

namespace armorflow::fluid {

struct MomentumSourceStats {
  std::size_t outsideGrid = 0;     // particles outside the grid (nothing deposited)
  std::size_t droppedNonZero = 0;  // of those, particles that carried a non-zero force
  std::size_t shifted = 0;         // particles whose stencil touched blocked cells (share moved)
  std::size_t allBlocked = 0;      // particles whose whole stencil was blocked (nothing deposited)
  std::size_t blockedNonZero = 0;  // of those, particles that carried a non-zero force
};

// Blocked cells (empty, or one flag per cell in GridSpec order; 1 = the cell takes no source,
// e.g. cfd::FlowSolver::solidMask(), the cells of a rigid obstacle): a particle's stencil weights
// are renormalised over its open cells, so that the reaction of a stone lying on a rigid core
// reaches the fluid next to the stone instead of being dropped inside the core. A particle whose
// stencil is blocked entirely deposits nothing (counted in MomentumSourceStats, and warned of).
using BlockedCells = std::vector<std::uint8_t>;

// Force on the fluid per cell (N, not per volume: divide by the cell volume for a source
// density), distributed with the same stencil as the porosity method / interpolation. The sum
// over cells equals −Σ exchangedForce over particles inside the grid (and not wholly in blocked
// cells) to round-off. `forces[i]` belongs to `particles[i]` (ids are checked: a mismatch throws
// armorflow::Error(Internal)); a `blocked` of the wrong size throws Error(Internal).
std::vector<Vec3> momentumSourceOnGrid(const GridSpec& grid,
                                       const std::vector<ParticleState>& particles,
                                       const std::vector<ParticleForce>& forces,
                                       InterpolationMethod method, const BlockedCells& blocked = {},
                                       MomentumSourceStats* stats = nullptr);

// Per cell, kg/s: the particles' drag coefficients beta_p (drag = beta_p (u - v)) distributed with
// the same stencil as momentumSourceOnGrid, so that -beta u can be made implicit in the fluid
// momentum equation (cfd::FlowSolver::setParticleMomentumSource). The sum over cells equals the
// sum of beta_p over the particles inside the grid (and not wholly in blocked cells); blocked
// cells as for momentumSourceOnGrid, so that the implicit part goes where the source goes.
std::vector<double> dragCoefficientOnGrid(const GridSpec& grid,
                                          const std::vector<ParticleState>& particles,
                                          const std::vector<ParticleForce>& forces,
                                          InterpolationMethod method,
                                          const BlockedCells& blocked = {});

// Per cell, m: Sauter-mean diameter d32 = sum V / sum (V / d) (= 6 sum V / sum A for spheres of
// volume-equivalent diameter d) of the particles whose centre lies in the cell; cells without a
// particle centre take the d32 of all particles in the grid (a cell touched only by the edge of
// a stone), and 0 when there are none. Feeds the porous terms of the k-epsilon model
// (cfd::FlowSolver::setParticleDiameter).
std::vector<double> sauterDiameterOnGrid(const GridSpec& grid,
                                         const std::vector<ParticleState>& particles);

}  // namespace armorflow::fluid
