// Porosity methods on plain inputs: exact volumes (ball inside a cell, ball cut by faces), clump
// overlaps counted once, conservation under smoothing, clamping, solid velocity of a rotating
// clump, volume outside the grid, errors, and a timing check.
#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <numbers>
#include <random>

#include "armorflow/common/Error.hpp"
#include "armorflow/common/Log.hpp"
#include "armorflow/dem/Porosity.hpp"
#include "armorflow/dem/PorosityGeometry.hpp"
#include "armorflow/dem/PorosityMethod.hpp"
#include "armorflow/dem/PorositySmoothing.hpp"

using namespace armorflow;
using namespace armorflow::dem;
using Eigen::Vector3d;

namespace {
constexpr double kPi = std::numbers::pi;
double ballVolume(double r) { return 4.0 / 3.0 * kPi * r * r * r; }

GridSpec makeGrid(Vector3d origin, Vector3d spacing, std::array<int, 3> counts) {
  GridSpec g;
  g.origin = origin;
  g.spacing = spacing;
  g.counts = counts;
  return g;
}

PorositySettings withMethod(const std::string& m) {
  PorositySettings s;
  s.method = m;
  return s;
}

PorosityBalls makeBalls(std::span<const Vector3d> c, std::span<const double> r,
                        std::span<const int> body = {}) {
  PorosityBalls b;
  b.centre = c;
  b.radius = r;
  b.body = body;
  return b;
}

double solidSum(const PorosityResult& r) {
  double s = 0.0;
  for (double v : r.solidVolume) s += v;
  return s;
}
}  // namespace

TEST(PorosityRegistry, ListsMethodsAndRefusesUnknownNames) {
  const auto names = porosityMethodNames();
  ASSERT_EQ(names.size(), 3u);
  EXPECT_EQ(names[0], "centre");
  for (const auto& m : porosityMethods()) {
    EXPECT_FALSE(m.description.empty());
    EXPECT_EQ(m.factory()->name(), m.name);
  }
  try {
    makePorosityMethod("voxel");
    FAIL() << "expected an error";
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), ExitCode::Config);
    EXPECT_NE(std::string(e.what()).find("'voxel'"), std::string::npos);
    EXPECT_NE(std::string(e.what()).find("centre, exact, volume"), std::string::npos);
  }
}

// Analytic: a ball wholly inside one cell; porosity 1 − V/Vc there and 1 elsewhere, for every
// method (absolute tolerance 1e-12).
TEST(PorosityMethods, BallInsideOneCell) {
  const GridSpec g = makeGrid(Vector3d(0, 0, 0), Vector3d(0.2, 0.2, 0.2), {3, 3, 3});
  const std::vector<Vector3d> c{Vector3d(0.3, 0.3, 0.3)};
  const std::vector<double> r{0.0545};
  PorosityBalls balls = makeBalls(c, r);
  for (const auto& m : porosityMethodNames()) {
    const PorosityResult res = computePorosity(g, balls, withMethod(m));
    for (int k = 0; k < 3; ++k)
      for (int j = 0; j < 3; ++j)
        for (int i = 0; i < 3; ++i) {
          const double expected =
              (i == 1 && j == 1 && k == 1) ? 1.0 - ballVolume(r[0]) / g.cellVolume() : 1.0;
          EXPECT_NEAR(res.porosity[g.index(i, j, k)], expected, 1e-12) << m;
        }
    EXPECT_NEAR(res.totalSolidVolume, ballVolume(r[0]), 1e-15);
    EXPECT_EQ(res.clampedCells, 0u);
    EXPECT_NEAR(res.volumeOutsideGrid, 0.0, 1e-18);
  }
}

// Analytic: a ball cut by the face x = 1 at distance 0.2 from its centre puts the cap
// π h² (3r − h)/3 (h = r − 0.2) into the right cell (tolerance 1e-12 of the ball volume);
// "centre" puts everything into the left cell. A ball centred on a grid node gives 1/8 per cell.
TEST(PorosityMethods, BallCutByCellFaces) {
  const GridSpec g = makeGrid(Vector3d(0, 0, 0), Vector3d(1, 1, 1), {2, 2, 2});
  const double r = 0.3, v = ballVolume(r);
  {
    const std::vector<Vector3d> c{Vector3d(0.8, 0.5, 0.5)};
    const std::vector<double> rr{r};
    PorosityBalls balls = makeBalls(c, rr);
    const double cap = sphereCapVolume(r, 0.2);
    for (const std::string m : {"exact", "volume"}) {
      const auto res = computePorosity(g, balls, withMethod(m));
      EXPECT_NEAR(res.solidVolume[g.index(1, 0, 0)], cap, 1e-12 * v) << m;
      EXPECT_NEAR(res.solidVolume[g.index(0, 0, 0)], v - cap, 1e-12 * v) << m;
    }
    const auto res = computePorosity(g, balls, withMethod("centre"));
    EXPECT_NEAR(res.solidVolume[g.index(0, 0, 0)], v, 1e-15);
    EXPECT_EQ(res.solidVolume[g.index(1, 0, 0)], 0.0);
  }
  {
    const std::vector<Vector3d> c{Vector3d(1, 1, 1)};
    const std::vector<double> rr{r};
    const auto res = computePorosity(g, makeBalls(c, rr), withMethod("exact"));
    for (double s : res.solidVolume) EXPECT_NEAR(s, v / 8, 1e-12 * v);
  }
}

// Two balls of one clump overlapping: their lens (analytic, sphereSphereOverlapVolume) is counted
// once. Owned volumes by line sampling: shared volume error < 1 % at 16 samples per radius,
// < 2 % at 8 (measured: see the printed figures). The clump straddles the face x = 1
// symmetrically, so each cell holds half the union: "volume" places the lens where it is (per-
// cell tolerance 1 % of the lens); "exact" only gets the total right.
TEST(PorosityMethods, ClumpOverlapCountedOnce) {
  const double r = 0.1, d = 0.1;
  const double lens = sphereSphereOverlapVolume(r, r, d);
  const double unionVolume = 2 * ballVolume(r) - lens;
  const std::vector<Vector3d> c{Vector3d(1 - d / 2, 0.5, 0.5), Vector3d(1 + d / 2, 0.5, 0.5)};
  const std::vector<double> rr{r, r};
  const std::vector<int> body{0, 0};
  PorosityBalls balls = makeBalls(c, rr, body);
  for (double q : {8.0, 16.0}) {
    const auto owned = ownedBallVolumes(balls, q);
    EXPECT_EQ(owned[0], ballVolume(r));  // the first ball owns all of itself
    const double sharedErr = std::abs((ballVolume(r) - owned[1]) - lens) / lens;
    std::printf("owned-volume shared-part error at %g samples/radius: %.3g %%\n", q,
                100 * sharedErr);
    EXPECT_LT(sharedErr, q >= 16 ? 0.01 : 0.02);
  }
  const GridSpec g = makeGrid(Vector3d(0, 0, 0), Vector3d(1, 1, 1), {2, 1, 1});
  for (const std::string m : {"centre", "exact", "volume"}) {
    const auto res = computePorosity(g, balls, withMethod(m));
    EXPECT_NEAR(res.totalSolidVolume, unionVolume, 0.01 * lens) << m;
    if (m == "volume") {
      EXPECT_NEAR(res.solidVolume[0], unionVolume / 2, 0.01 * lens);
      EXPECT_NEAR(res.solidVolume[1], unionVolume / 2, 0.01 * lens);
    }
    std::printf("%-6s left %.6e right %.6e (exact halves %.6e), per-cell error %.2f %% of lens\n",
                m.c_str(), res.solidVolume[0], res.solidVolume[1], unionVolume / 2,
                100 * std::abs(res.solidVolume[0] - unionVolume / 2) / lens);
  }
  // Different bodies are not merged: their overlap is a contact, counted twice.
  const std::vector<int> twoBodies{0, 1};
  const auto res = computePorosity(g, makeBalls(c, rr, twoBodies), withMethod("exact"));
  EXPECT_NEAR(res.totalSolidVolume, 2 * ballVolume(r), 1e-12);
}

// A 4-ball clump with triple overlaps against a fine Monte-Carlo-free reference: the union volume
// by "volume" with 64 samples/radius; "volume" at 8 within 0.5 % of the union, cell by cell.
TEST(PorosityMethods, MultiBallClumpConvergesCellByCell) {
  const GridSpec g = makeGrid(Vector3d(0, 0, 0), Vector3d(0.07, 0.07, 0.07), {6, 6, 6});
  const std::vector<Vector3d> c{Vector3d(0.20, 0.21, 0.19), Vector3d(0.25, 0.20, 0.22),
                                Vector3d(0.22, 0.26, 0.20), Vector3d(0.21, 0.22, 0.25)};
  const std::vector<double> rr{0.05, 0.04, 0.045, 0.035};
  const std::vector<int> body{0, 0, 0, 0};
  PorosityBalls balls = makeBalls(c, rr, body);
  PorositySettings fine = withMethod("volume");
  fine.samplesPerRadius = 64;
  const auto ref = computePorosity(g, balls, fine);
  const double total = ref.totalSolidVolume;
  for (const std::string m : {"volume", "exact"}) {
    const auto res = computePorosity(g, balls, withMethod(m));
    double maxCellErr = 0.0;
    for (std::size_t i = 0; i < ref.solidVolume.size(); ++i)
      maxCellErr = std::max(maxCellErr, std::abs(res.solidVolume[i] - ref.solidVolume[i]));
    std::printf("%-6s total error %.3g %%, largest cell error %.3g %% of the clump volume\n",
                m.c_str(), 100 * std::abs(res.totalSolidVolume - total) / total,
                100 * maxCellErr / total);
    EXPECT_NEAR(res.totalSolidVolume, total, 0.005 * total) << m;
    if (m == "volume") {
      EXPECT_LT(maxCellErr, 0.005 * total);
    } else {
      EXPECT_LT(maxCellErr, 0.05 * total);
    }
  }
}

// Conservation: Gaussian smoothing keeps the total solid volume (relative 1e-12), also at the grid
// walls, lowers the peak solid fraction, and leaves a uniform field uniform.
TEST(PorositySmoothing, ConservesSolidVolume) {
  const GridSpec g = makeGrid(Vector3d(0, 0, 0), Vector3d(0.05, 0.05, 0.05), {20, 12, 10});
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  std::vector<Vector3d> c;
  std::vector<double> r;
  for (int i = 0; i < 300; ++i) {
    c.emplace_back(u(rng) * 1.0, u(rng) * 0.6, u(rng) * 0.5);  // some cut by the grid walls
    r.push_back(0.01 + 0.03 * u(rng));
  }
  PorosityBalls balls = makeBalls(c, r);
  PorositySettings s;
  const auto raw = computePorosity(g, balls, s);
  s.smoothingLength = 0.11;
  const auto smooth = computePorosity(g, balls, s);
  EXPECT_NEAR(solidSum(smooth), solidSum(raw), 1e-12 * solidSum(raw));
  EXPECT_NEAR(smooth.totalSolidVolume, raw.totalSolidVolume, 1e-15);
  double minRaw = 1, minSmooth = 1;
  for (double p : raw.porosity) minRaw = std::min(minRaw, p);
  for (double p : smooth.porosity) minSmooth = std::min(minSmooth, p);
  EXPECT_GT(minSmooth, minRaw);

  std::vector<double> uniform(g.cellCount(), 2.5);
  smoothConservative(g, 0.2, uniform);
  for (double v : uniform) EXPECT_NEAR(v, 2.5, 1e-12);
}

// Clamping: an over-full cell (overlapping balls of different bodies, solid > cell volume) and a
// cell entirely inside a ball (porosity exactly 0) are clamped to the minimum, counted, warned
// once, and never NaN.
TEST(PorosityMethods, ClampsLowPorosityAndCountsIt) {
  const GridSpec g = makeGrid(Vector3d(0, 0, 0), Vector3d(0.1, 0.1, 0.1), {3, 1, 1});
  std::vector<Vector3d> c{Vector3d(0.15, 0.05, 0.05)};  // a ball covering the middle cell
  std::vector<double> r{0.1};
  for (int i = 0; i < 20; ++i) {  // 20 overlapping balls in the first cell
    c.emplace_back(0.05, 0.05, 0.05);
    r.push_back(0.04);
  }
  const Logger log("test.porosity");
  for (const auto& m : porosityMethodNames()) {
    const long before = log.warningCount();
    const auto res = computePorosity(g, makeBalls(c, r), withMethod(m), log);
    EXPECT_EQ(log.warningCount(), before + 1);
    for (double p : res.porosity) {
      EXPECT_FALSE(std::isnan(p));
      EXPECT_GE(p, 0.05);
      EXPECT_LE(p, 1.0);
    }
    EXPECT_EQ(res.porosity[0], 0.05) << m;
    EXPECT_LT(res.minPorosityUnclamped, 0.0);
    if (m != "centre") {
      EXPECT_EQ(res.clampedCells, 2u) << m;
      EXPECT_EQ(res.porosity[1], 0.05);
    }
  }
}

// Kinematics: a two-ball clump rotating about z at ω = 2 rad/s and moving at v = 0.1 m/s in x.
// Each ball in its own cell: u_s = v + ω × (x_ball − x_com); both in one cell: the symmetric
// clump averages to v. Exact to rounding (1e-12).
TEST(PorosityMethods, SolidVelocityOfRotatingClump) {
  const std::vector<Vector3d> c{Vector3d(0.3, 0.5, 0.5), Vector3d(0.7, 0.5, 0.5)};
  const std::vector<double> r{0.1, 0.1};
  const std::vector<int> body{0, 0};
  const std::vector<Vector3d> pos{Vector3d(0.5, 0.5, 0.5)};
  const std::vector<Vector3d> vel{Vector3d(0.1, 0, 0)};
  const std::vector<Vector3d> omega{Vector3d(0, 0, 2)};
  PorosityBalls balls = makeBalls(c, r, body);
  balls.bodyPosition = pos;
  balls.bodyVelocity = vel;
  balls.bodyAngularVelocity = omega;
  {
    const GridSpec g = makeGrid(Vector3d(0, 0, 0), Vector3d(0.5, 1, 1), {2, 1, 1});
    for (const auto& m : porosityMethodNames()) {
      const auto res = computePorosity(g, balls, withMethod(m));
      EXPECT_NEAR((res.solidVelocity[0] - Vector3d(0.1, -0.4, 0)).norm(), 0.0, 1e-12) << m;
      EXPECT_NEAR((res.solidVelocity[1] - Vector3d(0.1, 0.4, 0)).norm(), 0.0, 1e-12) << m;
    }
  }
  {
    const GridSpec g = makeGrid(Vector3d(0, 0, 0), Vector3d(1, 1, 1), {1, 1, 1});
    const auto res = computePorosity(g, balls, withMethod("exact"));
    EXPECT_NEAR((res.solidVelocity[0] - Vector3d(0.1, 0, 0)).norm(), 0.0, 1e-12);
  }
  // The same through per-ball velocities.
  const std::vector<Vector3d> bv{Vector3d(0.1, -0.4, 0), Vector3d(0.1, 0.4, 0)};
  PorosityBalls perBall = makeBalls(c, r, body);
  perBall.ballVelocity = bv;
  const GridSpec g = makeGrid(Vector3d(0, 0, 0), Vector3d(0.5, 1, 1), {2, 1, 1});
  const auto res = computePorosity(g, perBall, withMethod("exact"));
  EXPECT_NEAR((res.solidVelocity[1] - Vector3d(0.1, 0.4, 0)).norm(), 0.0, 1e-15);
}

// Volume outside the grid is ignored and reported: a ball centred on the grid's x = 0 face has
// half its volume outside (tolerance 1e-12 of the ball volume).
TEST(PorosityMethods, ReportsVolumeOutsideGrid) {
  const GridSpec g = makeGrid(Vector3d(0, 0, 0), Vector3d(1, 1, 1), {1, 1, 1});
  const std::vector<Vector3d> c{Vector3d(0, 0.5, 0.5), Vector3d(-3, 0.5, 0.5)};
  const std::vector<double> r{0.2, 0.1};
  for (const std::string m : {"exact", "volume"}) {
    const auto res = computePorosity(g, makeBalls(c, r), withMethod(m));
    EXPECT_NEAR(res.volumeOutsideGrid, ballVolume(0.2) / 2 + ballVolume(0.1),
                1e-12 * ballVolume(0.2));
    EXPECT_NEAR(res.totalSolidVolume, ballVolume(0.2) / 2, 1e-12 * ballVolume(0.2));
  }
}

TEST(PorosityMethods, RefusesBadInput) {
  const GridSpec g = makeGrid(Vector3d(0, 0, 0), Vector3d(1, 1, 1), {1, 1, 1});
  std::vector<Vector3d> c{Vector3d(0.5, 0.5, 0.5), Vector3d(NAN, 0.5, 0.5)};
  std::vector<double> r{0.1, 0.1};
  try {
    computePorosity(g, makeBalls(c, r), PorositySettings{});
    FAIL();
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), ExitCode::Numerical);
    EXPECT_NE(std::string(e.what()).find("ball 1"), std::string::npos);
  }
  c[1] = Vector3d(0.2, 0.2, 0.2);
  PorositySettings s;
  s.minPorosity = 0.0;
  EXPECT_THROW(computePorosity(g, makeBalls(c, r), s), Error);
  const std::vector<double> shortR{0.1};
  EXPECT_THROW(computePorosity(g, makeBalls(c, shortR), PorositySettings{}), Error);
}

// Determinism and speed: 10^5 balls (5000 clumps of 20) on a 10^5-cell grid. The same input gives
// bitwise the same output; "exact" with precomputed owned volumes should take well under 1 s in
// Release on 2 cores (asserted < 5 s to stay robust on loaded CI machines; the time is printed).
TEST(PorosityMethods, HundredThousandBallsIsFastAndDeterministic) {
  const GridSpec g = makeGrid(Vector3d(0, 0, 0), Vector3d(0.05, 0.05, 0.05), {100, 50, 20});
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  std::vector<Vector3d> c;
  std::vector<double> r;
  std::vector<int> body;
  std::vector<Vector3d> pos, vel, omega;
  for (int b = 0; b < 5000; ++b) {
    const Vector3d com(0.1 + 4.8 * u(rng), 0.1 + 2.3 * u(rng), 0.1 + 0.8 * u(rng));
    pos.push_back(com);
    vel.emplace_back(u(rng) - 0.5, u(rng) - 0.5, u(rng) - 0.5);
    omega.emplace_back(u(rng) - 0.5, u(rng) - 0.5, u(rng) - 0.5);
    for (int i = 0; i < 20; ++i) {
      c.push_back(com + 0.07 * Vector3d(u(rng) - 0.5, u(rng) - 0.5, u(rng) - 0.5));
      r.push_back(0.012 + 0.01 * u(rng));
      body.push_back(b);
    }
  }
  PorosityBalls balls = makeBalls(c, r, body);
  balls.bodyPosition = pos;
  balls.bodyVelocity = vel;
  balls.bodyAngularVelocity = omega;
  auto t0 = std::chrono::steady_clock::now();
  const std::vector<double> owned = ownedBallVolumes(balls);
  auto t1 = std::chrono::steady_clock::now();
  balls.ballVolume = owned;
  for (const auto& m : porosityMethodNames()) {
    const auto s0 = std::chrono::steady_clock::now();
    const auto a = computePorosity(g, balls, withMethod(m));
    const auto s1 = std::chrono::steady_clock::now();
    const double sec = std::chrono::duration<double>(s1 - s0).count();
    std::printf("%-6s 1e5 balls / 1e5 cells: %.3f s (solid %.5f m3, clamped %zu)\n", m.c_str(), sec,
                a.totalSolidVolume, a.clampedCells);
    if (m != "volume") {
      EXPECT_LT(sec, 5.0);
    }
    const auto b = computePorosity(g, balls, withMethod(m));
    EXPECT_EQ(a.porosity, b.porosity);
    EXPECT_EQ(a.solidVolume, b.solidVolume);
  }
  std::printf("ownedBallVolumes (once per run): %.3f s\n",
              std::chrono::duration<double>(t1 - t0).count());
}
