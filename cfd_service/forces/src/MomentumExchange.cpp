#include "armorflow/fluid/MomentumExchange.hpp"

#include "armorflow/common/Error.hpp"
#include "armorflow/common/Log.hpp"

namespace armorflow::fluid {

namespace {
void checkBlocked(const char* who, const GridSpec& grid, const BlockedCells& blocked) {
  if (!blocked.empty() && blocked.size() != grid.cellCount())
    throw Error(ExitCode::Internal, fmt() << who << ": " << blocked.size()
                                          << " blocked-cell flags for " << grid.cellCount()
                                          << " cells");
}

enum class Open { All, Shifted, None };

// The stencil's weights renormalised over its open (not blocked) cells; blocked cells keep weight
// 0. None when every cell of the stencil is blocked.
Open openCells(Stencil& s, const BlockedCells& blocked) {
  if (blocked.empty()) return Open::All;
  double open = 0.0;
  bool any = false;
  for (int n = 0; n < s.size; ++n) {
    const auto u = static_cast<std::size_t>(n);
    if (blocked[s.cell[u]]) {
      any = any || s.weight[u] > 0.0;
      s.weight[u] = 0.0;
    } else {
      open += s.weight[u];
    }
  }
  if (!any) return Open::All;
  if (!(open > 0.0)) return Open::None;
  for (int n = 0; n < s.size; ++n) s.weight[static_cast<std::size_t>(n)] /= open;
  return Open::Shifted;
}
}  // namespace

std::vector<Vec3> momentumSourceOnGrid(const GridSpec& grid,
                                       const std::vector<ParticleState>& particles,
                                       const std::vector<ParticleForce>& forces,
                                       InterpolationMethod method, const BlockedCells& blocked,
                                       MomentumSourceStats* stats) {
  if (particles.size() != forces.size())
    throw Error(ExitCode::Internal, fmt() << "momentumSourceOnGrid: " << particles.size()
                                          << " particles but " << forces.size() << " forces");
  checkBlocked("momentumSourceOnGrid", grid, blocked);
  MomentumSourceStats local;
  std::vector<Vec3> source(grid.cellCount(), Vec3::Zero());
  for (std::size_t n = 0; n < particles.size(); ++n) {
    if (particles[n].id != forces[n].id)
      throw Error(ExitCode::Internal, fmt() << "momentumSourceOnGrid: entry " << n
                                            << " has particle id " << particles[n].id
                                            << " but force id " << forces[n].id);
    const Vec3 reaction = -exchangedForce(forces[n]);
    auto stencil = stencilAt(grid, particles[n].position, method);
    if (!stencil) {
      ++local.outsideGrid;
      if (reaction.squaredNorm() > 0.0) ++local.droppedNonZero;
      continue;
    }
    const Open open = openCells(*stencil, blocked);
    if (open == Open::None) {
      ++local.allBlocked;
      if (reaction.squaredNorm() > 0.0) ++local.blockedNonZero;
      continue;
    }
    if (open == Open::Shifted) ++local.shifted;
    for (int s = 0; s < stencil->size; ++s) {
      const auto su = static_cast<std::size_t>(s);
      source[stencil->cell[su]] += stencil->weight[su] * reaction;
    }
  }
  if (local.droppedNonZero > 0) {
    static const Logger log("fluid.exchange");
    log.warning((fmt() << local.droppedNonZero
                       << " particle(s) outside the grid carried a fluid force; not deposited")
                    .str());
  }
  if (local.blockedNonZero > 0) {
    static const Logger log("fluid.exchange");
    log.warning((fmt() << local.blockedNonZero
                       << " particle(s) with their whole stencil in blocked (solid) cells carried "
                          "a fluid force; not deposited")
                    .str());
  }
  if (stats) *stats = local;
  return source;
}

std::vector<double> dragCoefficientOnGrid(const GridSpec& grid,
                                          const std::vector<ParticleState>& particles,
                                          const std::vector<ParticleForce>& forces,
                                          InterpolationMethod method, const BlockedCells& blocked) {
  if (particles.size() != forces.size())
    throw Error(ExitCode::Internal, fmt() << "dragCoefficientOnGrid: " << particles.size()
                                          << " particles but " << forces.size() << " forces");
  checkBlocked("dragCoefficientOnGrid", grid, blocked);
  std::vector<double> beta(grid.cellCount(), 0.0);
  for (std::size_t n = 0; n < particles.size(); ++n) {
    const double b = forces[n].dragCoefficient;
    if (!(b > 0.0)) continue;
    auto stencil = stencilAt(grid, particles[n].position, method);
    if (!stencil || openCells(*stencil, blocked) == Open::None) continue;
    for (int s = 0; s < stencil->size; ++s) {
      const auto su = static_cast<std::size_t>(s);
      beta[stencil->cell[su]] += stencil->weight[su] * b;
    }
  }
  return beta;
}

std::vector<double> sauterDiameterOnGrid(const GridSpec& grid,
                                         const std::vector<ParticleState>& particles) {
  std::vector<double> vol(grid.cellCount(), 0.0), vOverD(grid.cellCount(), 0.0);
  double allV = 0.0, allVOverD = 0.0;
  for (const auto& p : particles) {
    if (!(p.diameter > 0.0) || !(p.volume > 0.0)) continue;
    const auto c = grid.cellOf(p.position);
    if (!c) continue;
    const std::size_t q = grid.index((*c)[0], (*c)[1], (*c)[2]);
    vol[q] += p.volume;
    vOverD[q] += p.volume / p.diameter;
    allV += p.volume;
    allVOverD += p.volume / p.diameter;
  }
  const double all = allVOverD > 0.0 ? allV / allVOverD : 0.0;
  std::vector<double> d(grid.cellCount(), all);
  for (std::size_t q = 0; q < d.size(); ++q)
    if (vOverD[q] > 0.0) d[q] = vol[q] / vOverD[q];
  return d;
}

}  // namespace armorflow::fluid
