#include "armorflow/dem/VerletList.hpp"

#include <omp.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>

#include "armorflow/common/Error.hpp"
#include "armorflow/dem/Parallel.hpp"

namespace armorflow::dem {
namespace {

// Balls binned into a uniform grid of cubic cells (counting sort: deterministic order, balls of a
// cell in ascending index).
struct CellGrid {
  Vec3 lo;
  double size = 1.0;
  long dims[3] = {1, 1, 1};
  std::vector<std::uint32_t> start;  // cell c: [start[c], start[c+1]) in `balls`
  std::vector<std::uint32_t> balls;
  std::vector<std::uint32_t> cellOf;

  long cellIndex(long ix, long iy, long iz) const { return ix + dims[0] * (iy + dims[1] * iz); }
  long coord(double x, int d) const {
    const long c = static_cast<long>((x - lo[d]) / size);
    return std::clamp(c, 0L, dims[d] - 1);
  }

  void build(const std::vector<Vec3>& pos, double minCellSize) {
    const std::size_t n = pos.size();
    Vec3 hi = Vec3::Constant(-std::numeric_limits<double>::infinity());
    lo = -hi;
    for (const auto& p : pos) {
      lo = lo.cwiseMin(p);
      hi = hi.cwiseMax(p);
    }
    if (n == 0) lo = hi = Vec3::Zero();  // no balls: one empty cell (the bounds were +-inf)
    size = std::max(minCellSize, 1e-12);
    // Bound the cell count by ~4 per ball so a few far-flung balls cannot blow up the grid.
    const double maxCells = 4.0 * static_cast<double>(n) + 64.0;
    for (;;) {
      double total = 1.0;
      for (int d = 0; d < 3; ++d) {
        dims[d] = static_cast<long>((hi[d] - lo[d]) / size) + 1;
        total *= static_cast<double>(dims[d]);
      }
      if (total <= maxCells) break;
      size *= std::max(1.01, std::cbrt(total / maxCells));
    }
    const std::size_t ncell = static_cast<std::size_t>(dims[0] * dims[1] * dims[2]);
    start.assign(ncell + 1, 0);
    cellOf.resize(n);
    for (std::size_t i = 0; i < n; ++i) {
      const long c = cellIndex(coord(pos[i].x(), 0), coord(pos[i].y(), 1), coord(pos[i].z(), 2));
      cellOf[i] = static_cast<std::uint32_t>(c);
      ++start[static_cast<std::size_t>(c) + 1];
    }
    for (std::size_t c = 0; c < ncell; ++c) start[c + 1] += start[c];
    balls.resize(n);
    std::vector<std::uint32_t> fill(start.begin(), start.end() - 1);
    for (std::size_t i = 0; i < n; ++i) balls[fill[cellOf[i]]++] = static_cast<std::uint32_t>(i);
  }
};

// Chunk [begin, end) of n items for thread t of nt (contiguous, so concatenating the threads'
// outputs in thread order gives the serial order).
void chunk(std::size_t n, int t, int nt, std::size_t& begin, std::size_t& end) {
  begin = n * static_cast<std::size_t>(t) / static_cast<std::size_t>(nt);
  end = n * static_cast<std::size_t>(t + 1) / static_cast<std::size_t>(nt);
}

// Copies the history of pairs present in both rows (both sorted by partner).
void carryRow(const std::uint32_t* oldJ, const Vec3* oldShear, const Vec3* oldRoll,
              std::size_t oldN, const std::uint32_t* newJ, Vec3* newShear, Vec3* newRoll,
              std::size_t newN) {
  std::size_t a = 0, b = 0;
  while (a < oldN && b < newN) {
    if (oldJ[a] < newJ[b]) {
      ++a;
    } else if (newJ[b] < oldJ[a]) {
      ++b;
    } else {
      newShear[b] = oldShear[a];
      newRoll[b] = oldRoll[a];
      ++a;
      ++b;
    }
  }
}

}  // namespace

bool VerletList::needsRebuild(const BallArrays& balls) const {
  const std::size_t n = balls.size();
  if (!valid_ || reference_.size() != n) return true;
  const double limit2 = 0.25 * skin_ * skin_;
  const Vec3* x = balls.position.data();
  const Vec3* r = reference_.data();
  double worst = 0.0;
#pragma omp parallel for num_threads(threads_) if (n >= kMinParallelItems) schedule(static) \
    reduction(max                                                                           \
              : worst)
  for (std::size_t i = 0; i < n; ++i) worst = std::max(worst, (x[i] - r[i]).squaredNorm());
  return worst > limit2;
}

void VerletList::build(const BallArrays& balls, const WallSet& walls) {
  const std::size_t n = balls.size();
  double rmax = 0.0;
  for (double r : balls.radius) rmax = std::max(rmax, r);
  CellGrid grid;
  grid.build(balls.position, 2.0 * rmax + skin_);

  const int nt = std::max(1, threads_);
  std::vector<std::vector<std::uint32_t>> rowsJ(static_cast<std::size_t>(nt));
  std::vector<std::vector<std::uint32_t>> rowsW(static_cast<std::size_t>(nt));
  std::vector<std::uint32_t> countJ(n), countW(n);
  const std::size_t nwall = walls.size();

#pragma omp parallel num_threads(nt) if (n >= kMinParallelItems)
  {
    const int t = omp_get_thread_num();
    std::size_t i0 = 0, i1 = 0;
    chunk(n, t, omp_get_num_threads(), i0, i1);
    auto& outJ = rowsJ[static_cast<std::size_t>(t)];
    auto& outW = rowsW[static_cast<std::size_t>(t)];
    outJ.clear();
    outW.clear();
    for (std::size_t i = i0; i < i1; ++i) {
      const Vec3 xi = balls.position[i];
      const double ri = balls.radius[i];
      const std::uint32_t bi = balls.body[i];
      const std::size_t rowStart = outJ.size();
      const long cx = grid.coord(xi.x(), 0), cy = grid.coord(xi.y(), 1), cz = grid.coord(xi.z(), 2);
      for (long z = std::max(0L, cz - 1); z <= std::min(grid.dims[2] - 1, cz + 1); ++z)
        for (long y = std::max(0L, cy - 1); y <= std::min(grid.dims[1] - 1, cy + 1); ++y)
          for (long x = std::max(0L, cx - 1); x <= std::min(grid.dims[0] - 1, cx + 1); ++x) {
            const auto c = static_cast<std::size_t>(grid.cellIndex(x, y, z));
            for (std::uint32_t k = grid.start[c]; k < grid.start[c + 1]; ++k) {
              const std::uint32_t j = grid.balls[k];
              if (j <= i || balls.body[j] == bi) continue;
              const double cut = ri + balls.radius[j] + skin_;
              if ((balls.position[j] - xi).squaredNorm() < cut * cut) outJ.push_back(j);
            }
          }
      std::sort(outJ.begin() + static_cast<std::ptrdiff_t>(rowStart), outJ.end());
      countJ[i] = static_cast<std::uint32_t>(outJ.size() - rowStart);
      const std::size_t wallStart = outW.size();
      for (std::size_t w = 0; w < nwall; ++w)
        if (walls.proximity(w, xi).distance < ri + skin_)
          outW.push_back(static_cast<std::uint32_t>(w));
      countW[i] = static_cast<std::uint32_t>(outW.size() - wallStart);
    }
  }

  // Keep the old lists to carry their history over.
  std::vector<std::uint32_t> oldBegin, oldJ, oldWallBegin, oldWallId;
  std::vector<Vec3> oldShear, oldRoll, oldWallShear, oldWallRoll;
  oldBegin.swap(pairBegin);
  oldJ.swap(pairJ);
  oldShear.swap(pairShear);
  oldRoll.swap(pairRoll);
  oldWallBegin.swap(wallBegin);
  oldWallId.swap(wallId);
  oldWallShear.swap(wallShear);
  oldWallRoll.swap(wallRoll);

  pairBegin.assign(n + 1, 0);
  wallBegin.assign(n + 1, 0);
  for (std::size_t i = 0; i < n; ++i) {
    pairBegin[i + 1] = pairBegin[i] + countJ[i];
    wallBegin[i + 1] = wallBegin[i] + countW[i];
  }
  pairJ.clear();
  wallId.clear();
  pairJ.reserve(pairBegin[n]);
  wallId.reserve(wallBegin[n]);
  for (int t = 0; t < nt; ++t) {
    pairJ.insert(pairJ.end(), rowsJ[static_cast<std::size_t>(t)].begin(),
                 rowsJ[static_cast<std::size_t>(t)].end());
    wallId.insert(wallId.end(), rowsW[static_cast<std::size_t>(t)].begin(),
                  rowsW[static_cast<std::size_t>(t)].end());
  }
  const std::size_t np = pairJ.size(), nw = wallId.size();
  pairShear.assign(np, Vec3::Zero());
  pairRoll.assign(np, Vec3::Zero());
  pairTouching.assign(np, 0);
  wallShear.assign(nw, Vec3::Zero());
  wallRoll.assign(nw, Vec3::Zero());

  // Rows of balls that existed before (balls are only ever appended).
  const std::size_t nOld = oldBegin.empty() ? 0 : std::min(n, oldBegin.size() - 1);
#pragma omp parallel for num_threads(nt) if (n >= kMinParallelItems) schedule(static)
  for (std::size_t i = 0; i < nOld; ++i) {
    carryRow(oldJ.data() + oldBegin[i], oldShear.data() + oldBegin[i], oldRoll.data() + oldBegin[i],
             oldBegin[i + 1] - oldBegin[i], pairJ.data() + pairBegin[i],
             pairShear.data() + pairBegin[i], pairRoll.data() + pairBegin[i],
             pairBegin[i + 1] - pairBegin[i]);
    carryRow(oldWallId.data() + oldWallBegin[i], oldWallShear.data() + oldWallBegin[i],
             oldWallRoll.data() + oldWallBegin[i], oldWallBegin[i + 1] - oldWallBegin[i],
             wallId.data() + wallBegin[i], wallShear.data() + wallBegin[i],
             wallRoll.data() + wallBegin[i], wallBegin[i + 1] - wallBegin[i]);
  }

  // Carried history marks the pair as (possibly) touching, so that it is cleared if it is not.
  for (std::size_t p = 0; p < np; ++p)
    pairTouching[p] = (!pairShear[p].isZero(0.0) || !pairRoll[p].isZero(0.0)) ? 1 : 0;

  // Blocks of rows and the range of partners each one writes to.
  const std::size_t nBlocks = (n + kBlockRows - 1) / kBlockRows;
  blockEnd.assign(nBlocks, 0);
  blockOffset.assign(nBlocks + 1, 0);
  for (std::size_t k = 0; k < nBlocks; ++k) {
    const std::size_t i0 = k * kBlockRows, i1 = std::min(n, i0 + kBlockRows);
    std::uint32_t end = static_cast<std::uint32_t>(i1);
    for (std::size_t p = pairBegin[i0]; p < pairBegin[i1]; ++p) end = std::max(end, pairJ[p] + 1);
    blockEnd[k] = end;
    blockOffset[k + 1] = blockOffset[k] + (end - i0);
  }
  blockForce.assign(blockOffset[nBlocks], Vec3::Zero());
  blockTorque.assign(blockOffset[nBlocks], Vec3::Zero());

  reference_ = balls.position;
  valid_ = true;
  ++builds_;
}

std::vector<ContactHistory> VerletList::history() const {
  std::vector<ContactHistory> out;
  const std::size_t n = pairBegin.empty() ? 0 : pairBegin.size() - 1;
  for (std::size_t i = 0; i < n; ++i) {
    const auto bi = static_cast<std::uint32_t>(i);
    for (std::uint32_t k = wallBegin[i]; k < wallBegin[i + 1]; ++k)
      if (!wallShear[k].isZero(0.0) || !wallRoll[k].isZero(0.0))
        out.push_back({bi, wallId[k], true, wallShear[k], wallRoll[k]});
    for (std::uint32_t p = pairBegin[i]; p < pairBegin[i + 1]; ++p)
      if (!pairShear[p].isZero(0.0) || !pairRoll[p].isZero(0.0))
        out.push_back({bi, pairJ[p], false, pairShear[p], pairRoll[p]});
  }
  return out;
}

void VerletList::setHistory(const std::vector<ContactHistory>& entries) {
  const std::size_t n = pairBegin.empty() ? 0 : pairBegin.size() - 1;
  for (const auto& e : entries) {
    if (e.ball >= n)
      throw ioError("DEM state: contact history of ball " + std::to_string(e.ball) +
                    " but the scene has " + std::to_string(n) + " balls");
    const auto& begin = e.wall ? wallBegin : pairBegin;
    const auto& ids = e.wall ? wallId : pairJ;
    const auto first = ids.begin() + begin[e.ball];
    const auto last = ids.begin() + begin[e.ball + 1];
    const auto it = std::lower_bound(first, last, e.partner);
    if (it == last || *it != e.partner)
      throw ioError("DEM state: contact (ball " + std::to_string(e.ball) +
                    (e.wall ? ", wall " : ", ball ") + std::to_string(e.partner) +
                    ") has history but the balls are not neighbours: the state does not belong "
                    "to this scene");
    const auto k = static_cast<std::size_t>(it - ids.begin());
    (e.wall ? wallShear : pairShear)[k] = e.shear;
    (e.wall ? wallRoll : pairRoll)[k] = e.roll;
    if (!e.wall) pairTouching[k] = 1;
  }
}

}  // namespace armorflow::dem
