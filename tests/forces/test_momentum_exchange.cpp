// Reaction on the fluid: momentum conservation of the exchange to round-off, for both stencils.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "armorflow/cfd/FlowSolver.hpp"
#include "armorflow/common/Error.hpp"
#include "armorflow/fluid/DragLaws.hpp"
#include "armorflow/fluid/MomentumExchange.hpp"
#include "armorflow/fluid/ParticleForceModel.hpp"

using namespace armorflow;
using namespace armorflow::fluid;

namespace {
GridSpec grid435() {
  GridSpec g;
  g.origin = Vec3(-1.0, 0.5, 0.0);
  g.spacing = Vec3(0.25, 0.4, 0.3);
  g.counts = {4, 3, 5};
  return g;
}
Vec3 randomVec(std::mt19937_64& rng, double scale) {
  std::uniform_real_distribution<double> u(-scale, scale);
  return {u(rng), u(rng), u(rng)};
}

// n particles (ids 0 .. n-1) at uniform random positions in the box [lo, hi], each with the force
// force(rng) draws right after its position.
template <class MakeForce>
void randomParticles(std::mt19937_64& rng, std::uint64_t n, const Vec3& lo, const Vec3& hi,
                     MakeForce force, std::vector<ParticleState>& ps,
                     std::vector<ParticleForce>& fs) {
  std::uniform_real_distribution<double> ux(lo.x(), hi.x()), uy(lo.y(), hi.y()), uz(lo.z(), hi.z());
  for (std::uint64_t i = 0; i < n; ++i) {
    ParticleState p;
    p.id = i;
    const double x = ux(rng), y = uy(rng), z = uz(rng);
    p.position = Vec3(x, y, z);
    ParticleForce f = force(rng);
    f.id = i;
    ps.push_back(p);
    fs.push_back(f);
  }
}
}  // namespace

TEST(MomentumExchange, TotalIsEqualAndOppositeToRoundOff) {
  // 500 particles anywhere in (and some outside) the grid with random force parts. Sum over cells
  // + Σ exchangedForce (particles inside) = 0 to 1e-13 of Σ |F| (round-off); buoyancy and
  // pressure-gradient parts must not appear in the source.
  const GridSpec g = grid435();
  std::mt19937_64 rng(11);
  std::vector<ParticleState> particles;
  std::vector<ParticleForce> forces;
  randomParticles(
      rng, 500, Vec3(-1.1, 0.45, -0.05), Vec3(0.1, 1.75, 1.55),
      [](std::mt19937_64& r) {
        ParticleForce f;
        f.drag = randomVec(r, 10);
        f.lift = randomVec(r, 1);
        f.addedMass = randomVec(r, 2);
        f.history = randomVec(r, 0.5);
        f.turbulent = randomVec(r, 3);
        f.buoyancy = randomVec(r, 100);
        f.pressureGradient = randomVec(r, 100);
        return f;
      },
      particles, forces);
  for (auto method : {InterpolationMethod::Centre, InterpolationMethod::Trilinear}) {
    MomentumSourceStats stats;
    const auto source = momentumSourceOnGrid(g, particles, forces, method, {}, &stats);
    ASSERT_EQ(source.size(), g.cellCount());
    Vec3 sum = Vec3::Zero(), particleSum = Vec3::Zero();
    double scale = 0;
    for (const auto& s : source) sum += s;
    std::size_t inside = 0;
    for (std::size_t i = 0; i < particles.size(); ++i) {
      if (!g.cellOf(particles[i].position)) continue;
      ++inside;
      particleSum += exchangedForce(forces[i]);
      scale += exchangedForce(forces[i]).norm();
    }
    EXPECT_EQ(stats.outsideGrid, particles.size() - inside);
    EXPECT_GT(stats.outsideGrid, 0u);
    EXPECT_LT((sum + particleSum).norm(), 1e-13 * scale) << toString(method);
  }
}

TEST(MomentumExchange, CentreDepositsInOwnCellTrilinearSpreads) {
  const GridSpec g = grid435();
  ParticleState p;
  p.id = 3;
  p.position = g.cellCentre(1, 1, 2) + Vec3(0.05, 0.0, 0.0);
  ParticleForce f;
  f.id = 3;
  f.drag = Vec3(1.0, 0.0, 0.0);
  const auto c = momentumSourceOnGrid(g, {p}, {f}, InterpolationMethod::Centre);
  EXPECT_EQ(c[g.index(1, 1, 2)], Vec3(-1.0, 0.0, 0.0));
  const auto t = momentumSourceOnGrid(g, {p}, {f}, InterpolationMethod::Trilinear);
  // 0.05 of a 0.25 cell towards i = 2: weights 0.8 / 0.2 (tol 1e-15).
  EXPECT_NEAR(t[g.index(1, 1, 2)].x(), -0.8, 1e-15);
  EXPECT_NEAR(t[g.index(2, 1, 2)].x(), -0.2, 1e-15);
}

TEST(MomentumExchange, ModelForcesConserveMomentum) {
  // Through the model: drag + lift + added mass + turbulent from a sheared flow.
  ForceSettings s;
  s.interpolation = InterpolationMethod::Trilinear;
  s.lift.enabled = s.addedMass.enabled = s.turbulentDispersion.enabled = true;
  ParticleForceModel model(s);
  FlowField flow;
  flow.grid = grid435();
  flow.velocity.resize(flow.grid.cellCount());
  flow.k.assign(flow.grid.cellCount(), 0.01);
  for (std::size_t i = 0; i < flow.velocity.size(); ++i)
    flow.velocity[i] = Vec3(0.3 + 0.01 * static_cast<double>(i), 0.0, 0.02);
  std::vector<ParticleState> p;
  for (std::uint64_t i = 0; i < 50; ++i) {
    ParticleState q;
    q.id = i;
    q.position = Vec3(-0.95 + 0.018 * static_cast<double>(i), 0.6 + 0.02 * static_cast<double>(i),
                      0.1 + 0.028 * static_cast<double>(i));
    q.diameter = 0.05;
    q.volume = sphereVolume(0.05);
    p.push_back(q);
  }
  std::vector<ParticleForce> f;
  model.compute(flow, p, 0.0, 1e-3, f);
  const auto source = momentumSourceOnGrid(flow.grid, p, f, s.interpolation);
  Vec3 sum = Vec3::Zero(), ref = Vec3::Zero();
  double scale = 0;
  for (const auto& x : source) sum += x;
  for (const auto& x : f) {
    ref += exchangedForce(x);
    scale += exchangedForce(x).norm();
  }
  EXPECT_GT(scale, 0.0);
  EXPECT_LT((sum + ref).norm(), 1e-13 * scale);
}

TEST(MomentumExchange, MismatchedIdsAreAnError) {
  ParticleState p;
  p.id = 1;
  ParticleForce f;
  f.id = 2;
  EXPECT_THROW(momentumSourceOnGrid(grid435(), {p}, {f}, InterpolationMethod::Centre), Error);
  EXPECT_THROW(momentumSourceOnGrid(grid435(), {p}, {}, InterpolationMethod::Centre), Error);
}

TEST(Interpolation, MatchesPorosityMethods) {
  EXPECT_EQ(interpolationForPorosityMethod("centre"), InterpolationMethod::Centre);
  EXPECT_EQ(interpolationForPorosityMethod("exact"), InterpolationMethod::Trilinear);
  EXPECT_EQ(interpolationForPorosityMethod("volume"), InterpolationMethod::Trilinear);
  EXPECT_THROW(interpolationForPorosityMethod("voronoi"), Error);
  EXPECT_EQ(interpolationMethodFromString("trilinear"), InterpolationMethod::Trilinear);
  EXPECT_THROW(interpolationMethodFromString("cubic"), Error);
}

// Sauter-mean diameter per cell, d32 = sum V / sum (V/d): two spheres of 0.1 m and 0.2 m in one
// cell give (1 + 8) / (1/0.1 + 8/0.2) = 0.18 m; a third of 0.05 m alone in another cell gives
// 0.05 m; cells without a centre take the d32 of all three, (9 + 0.125) / (50 + 2.5) = 0.173810 m
// (volumes in units of pi/6 * 0.1^3).
TEST(MomentumExchange, SauterDiameterPerCell) {
  GridSpec g;
  g.counts = {3, 1, 1};
  g.spacing = Vec3(1.0, 1.0, 1.0);
  auto sphere = [](double d, Vec3 x) {
    ParticleState p;
    p.position = x;
    p.diameter = d;
    p.volume = M_PI / 6.0 * d * d * d;
    return p;
  };
  const std::vector<ParticleState> ps{
      sphere(0.1, Vec3(0.5, 0.5, 0.5)), sphere(0.2, Vec3(0.6, 0.4, 0.5)),
      sphere(0.05, Vec3(1.5, 0.5, 0.5)), sphere(0.3, Vec3(7.0, 0.5, 0.5))};  // outside: ignored
  const auto d = sauterDiameterOnGrid(g, ps);
  ASSERT_EQ(d.size(), 3u);
  EXPECT_NEAR(d[0], 0.18, 1e-14);
  EXPECT_NEAR(d[1], 0.05, 1e-14);
  EXPECT_NEAR(d[2], 9.125 / 52.5, 1e-14);
  EXPECT_EQ(sauterDiameterOnGrid(g, {}), std::vector<double>(3, 0.0));
}

// The drag coefficients per cell (semi-implicit drag in the fluid) go where the drag's reaction
// goes: for a particle whose only force is drag = beta (u - v), cell by cell
// source = -beta_cell (u - v) (1e-15), and the total is the sum over the particles in the grid.
TEST(MomentumExchange, DragCoefficientFollowsTheDragStencil) {
  const GridSpec g = grid435();
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> ub(0.1, 20.0);
  const Vec3 slip(0.3, -0.1, 0.05);
  for (auto method : {InterpolationMethod::Centre, InterpolationMethod::Trilinear}) {
    std::vector<ParticleState> ps;
    std::vector<ParticleForce> fs;
    randomParticles(
        rng, 200, Vec3(-1.1, 0.45, -0.05), Vec3(0.1, 1.75, 1.55),
        [&](std::mt19937_64& r) {
          ParticleForce f;
          f.dragCoefficient = ub(r);
          f.drag = f.dragCoefficient * slip;
          return f;
        },
        ps, fs);
    double inGrid = 0.0;
    for (std::size_t i = 0; i < ps.size(); ++i)
      if (g.cellOf(ps[i].position)) inGrid += fs[i].dragCoefficient;
    const auto beta = dragCoefficientOnGrid(g, ps, fs, method);
    const auto source = momentumSourceOnGrid(g, ps, fs, method);
    ASSERT_EQ(beta.size(), g.cellCount());
    double sum = 0.0;
    for (std::size_t c = 0; c < beta.size(); ++c) {
      sum += beta[c];
      EXPECT_LT((source[c] + beta[c] * slip).norm(), 1e-13 * (1.0 + beta[c])) << c;
    }
    EXPECT_NEAR(sum, inGrid, 1e-12 * inGrid) << toString(method);
  }
}

// Blocked cells (a rigid obstacle's solid cells) take no share: a particle's trilinear weights
// are renormalised over its open cells. 0.05 of a 0.25 cell towards i = 2 and 0.1 of a 0.4 cell
// towards j = 2 (weights 0.8 x 0.75 = 0.6, 0.2 x 0.75 = 0.15, 0.8 x 0.25 = 0.2, 0.2 x 0.25 = 0.05
// in the plane k = 2): with (2, 1, 2) and (2, 2, 2) blocked the open shares 0.6 and 0.2 become 0.75
// and 0.25 (1e-15), the total stays -F, and the drag coefficient follows the same weights.
TEST(MomentumExchange, BlockedCellsTakeNoShareAndTheTotalIsKept) {
  const GridSpec g = grid435();
  ParticleState p;
  p.id = 3;
  p.position = g.cellCentre(1, 1, 2) + Vec3(0.05, 0.1, 0.0);
  ParticleForce f;
  f.id = 3;
  f.drag = Vec3(1.0, 0.0, -0.5);
  f.dragCoefficient = 2.0;
  BlockedCells blocked(g.cellCount(), 0);
  blocked[g.index(2, 1, 2)] = blocked[g.index(2, 2, 2)] = 1;
  MomentumSourceStats stats;
  const auto s = momentumSourceOnGrid(g, {p}, {f}, InterpolationMethod::Trilinear, blocked, &stats);
  EXPECT_EQ(stats.shifted, 1u);
  EXPECT_EQ(stats.allBlocked, 0u);
  EXPECT_NEAR(s[g.index(1, 1, 2)].x(), -0.75, 1e-15);
  EXPECT_NEAR(s[g.index(1, 2, 2)].x(), -0.25, 1e-15);
  EXPECT_EQ(s[g.index(2, 1, 2)], Vec3::Zero());
  EXPECT_EQ(s[g.index(2, 2, 2)], Vec3::Zero());
  Vec3 sum = Vec3::Zero();
  for (const auto& x : s) sum += x;
  EXPECT_LT((sum + f.drag).norm(), 1e-15);
  const auto beta = dragCoefficientOnGrid(g, {p}, {f}, InterpolationMethod::Trilinear, blocked);
  EXPECT_NEAR(beta[g.index(1, 1, 2)], 1.5, 1e-15);
  EXPECT_NEAR(beta[g.index(1, 2, 2)], 0.5, 1e-15);
  EXPECT_EQ(beta[g.index(2, 1, 2)], 0.0);
  // Without the flags the blocked cells would have taken 0.15 and 0.05 of it.
  const auto open = momentumSourceOnGrid(g, {p}, {f}, InterpolationMethod::Trilinear);
  EXPECT_NEAR(open[g.index(2, 1, 2)].x(), -0.15, 1e-15);
  EXPECT_NEAR(open[g.index(2, 2, 2)].x(), -0.05, 1e-15);
}

// Random particles over a grid whose lower third is blocked: the source in blocked cells is zero,
// the total is -sum exchangedForce over the particles with at least one open stencil cell
// (1e-13 of sum |F|), and the particles with every stencil cell blocked are counted.
TEST(MomentumExchange, BlockedCellsKeepMomentumOfEveryParticleWithAnOpenCell) {
  const GridSpec g = grid435();
  BlockedCells blocked(g.cellCount(), 0);
  for (int k = 0; k < 2; ++k)
    for (int j = 0; j < g.counts[1]; ++j)
      for (int i = 0; i < g.counts[0]; ++i) blocked[g.index(i, j, k)] = 1;
  std::mt19937_64 rng(17);
  std::vector<ParticleState> ps;
  std::vector<ParticleForce> fs;
  randomParticles(
      rng, 300, Vec3(-1.0, 0.5, 0.0), Vec3(0.0, 1.7, 1.5),
      [](std::mt19937_64& r) {
        ParticleForce f;
        f.drag = randomVec(r, 10);
        f.turbulent = randomVec(r, 1);
        return f;
      },
      ps, fs);
  for (auto method : {InterpolationMethod::Centre, InterpolationMethod::Trilinear}) {
    MomentumSourceStats stats;
    const auto source = momentumSourceOnGrid(g, ps, fs, method, blocked, &stats);
    Vec3 sum = Vec3::Zero(), ref = Vec3::Zero();
    double scale = 0.0;
    std::size_t allBlocked = 0, touched = 0;
    for (std::size_t c = 0; c < source.size(); ++c) {
      if (blocked[c]) {
        EXPECT_EQ(source[c], Vec3::Zero()) << c;
      }
      sum += source[c];
    }
    for (std::size_t i = 0; i < ps.size(); ++i) {
      const auto st = stencilAt(g, ps[i].position, method);
      ASSERT_TRUE(st);
      int open = 0, shut = 0;
      for (int n = 0; n < st->size; ++n) {
        const auto u = static_cast<std::size_t>(n);
        if (st->weight[u] <= 0.0) continue;
        (blocked[st->cell[u]] ? shut : open) += 1;
      }
      if (open == 0) {
        ++allBlocked;
        continue;
      }
      if (shut > 0) ++touched;
      ref += exchangedForce(fs[i]);
      scale += exchangedForce(fs[i]).norm();
    }
    EXPECT_GT(allBlocked, 0u) << toString(method);
    EXPECT_EQ(stats.allBlocked, allBlocked) << toString(method);
    EXPECT_EQ(stats.blockedNonZero, allBlocked) << toString(method);
    EXPECT_EQ(stats.shifted, touched) << toString(method);
    EXPECT_LT((sum + ref).norm(), 1e-13 * scale) << toString(method);
  }
  EXPECT_THROW(momentumSourceOnGrid(g, ps, fs, InterpolationMethod::Centre, BlockedCells(7, 0)),
               Error);
  EXPECT_THROW(dragCoefficientOnGrid(g, ps, fs, InterpolationMethod::Centre, BlockedCells(7, 0)),
               Error);
}

// Stones lying on a rigid core: a box obstacle fills z < 0.2 m of a 0.1 m grid, 20 stones lie
// with their centres at z = 0.22 m, so that 0.3 of each trilinear stencil falls in the obstacle's
// solid cells (centres at z = 0.15 m). Deposited with the solver's solid mask, the solver drops
// nothing and applies the whole reaction (1e-13 relative); deposited without it, it drops 0.3 of
// it (the defect of every flume campaign before session 12: 4-6 N per coupling step lost).
TEST(MomentumExchange, StonesOnARigidCoreReturnTheirWholeReactionToTheFluid) {
  GridSpec g;
  g.counts = {8, 4, 6};
  g.spacing = Vec3(0.1, 0.1, 0.1);
  cfd::CfdSettings s;
  s.boxes.push_back({Vec3(-1.0, -1.0, -1.0), Vec3(2.0, 2.0, 0.2)});
  cfd::FlowSolver solver(s, g);
  std::vector<ParticleState> ps;
  std::vector<ParticleForce> fs;
  Vec3 total = Vec3::Zero();
  for (std::uint64_t i = 0; i < 20; ++i) {
    ParticleState p;
    p.id = i;
    p.position =
        Vec3(0.12 + 0.028 * static_cast<double>(i), 0.13 + 0.007 * static_cast<double>(i), 0.22);
    ParticleForce f;
    f.id = i;
    f.drag = Vec3(0.5 + 0.01 * static_cast<double>(i), 0.02, 0.1);
    ps.push_back(p);
    fs.push_back(f);
    total += f.drag;
  }
  const auto method = InterpolationMethod::Trilinear;
  solver.setParticleMomentumSource(momentumSourceOnGrid(g, ps, fs, method, solver.solidMask()));
  EXPECT_LT(solver.droppedMomentumSource().norm(), 1e-13 * total.norm());
  EXPECT_LT((solver.appliedMomentumSource() + total).norm(), 1e-13 * total.norm());
  solver.setParticleMomentumSource(momentumSourceOnGrid(g, ps, fs, method));
  EXPECT_LT((solver.droppedMomentumSource() + 0.3 * total).norm(), 1e-12 * total.norm());
}
