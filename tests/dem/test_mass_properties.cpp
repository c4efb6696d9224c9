// Mass properties of clumps (union of overlapping balls) against exact values.
//  * Two overlapping balls: volume = V1 + V2 − V_lens with the lens formula (Weisstein,
//    "Sphere–Sphere Intersection"); centroid and inertia by exact integration of the solid of
//    revolution along the axis (Gauss–Legendre on each polynomial piece, exact to rounding).
//  * The octree error is below its rigorous bound at every resolution; the bound is O(h) (it halves
//    with each doubling of the resolution, 16 → 128 leaves per radius) and loose: the observed
//    error is ~1000× smaller and not monotone (midpoint errors cancel irregularly), so the test
//    asks for a 10× drop from 16 to 128 and a relative error < 1e-4 at the default 128.
//  * A single ball is analytic (exact to 1e-15).
#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <cstdio>

#include "armorflow/dem/MassProperties.hpp"
#include "armorflow/dem/RigidShape.hpp"

using namespace armorflow::dem;

namespace {

struct Exact {
  double volume, centroid, iAxial, iPerp;  // iPerp about the centroid
};

// Solid of revolution of two balls on the x axis: ball 1 (radius r1) at 0, ball 2 (r2) at d.
Exact exactTwoBalls(double r1, double r2, double d) {
  const double xs = (r1 * r1 - r2 * r2 + d * d) / (2 * d);  // where the profiles cross
  auto rho2 = [&](double x) { return x < xs ? r1 * r1 - x * x : r2 * r2 - (x - d) * (x - d); };
  // 5-point Gauss–Legendre: exact for polynomials of degree ≤ 9 (integrands here are ≤ 4).
  const std::array<double, 5> gx{0.0, -0.5384693101056831, 0.5384693101056831, -0.9061798459386640,
                                 0.9061798459386640};
  const std::array<double, 5> gw{0.5688888888888889, 0.4786286704993665, 0.4786286704993665,
                                 0.2369268850561891, 0.2369268850561891};
  double v = 0, mx = 0, ia = 0, ipo = 0;
  for (auto [a, b] : {std::pair{-r1, xs}, std::pair{xs, d + r2}}) {
    for (int k = 0; k < 5; ++k) {
      const double x = 0.5 * (a + b) + 0.5 * (b - a) * gx[k];
      const double w = 0.5 * (b - a) * gw[k];
      const double q = rho2(x);
      v += w * M_PI * q;
      mx += w * M_PI * q * x;
      ia += w * 0.5 * M_PI * q * q;
      ipo += w * (0.25 * M_PI * q * q + M_PI * q * x * x);
    }
  }
  const double c = mx / v;
  return {v, c, ia, ipo - v * c * c};
}

double lensVolume(double r1, double r2, double d) {
  return M_PI * std::pow(r1 + r2 - d, 2) *
         (d * d + 2 * d * r2 - 3 * r2 * r2 + 2 * d * r1 + 6 * r1 * r2 - 3 * r1 * r1) / (12 * d);
}

}  // namespace

TEST(MassProperties, ExactReferenceAgreesWithLensFormula) {
  const double r1 = 1.0, r2 = 0.7, d = 0.9;
  const Exact e = exactTwoBalls(r1, r2, d);
  const double v = 4.0 / 3.0 * M_PI * (r1 * r1 * r1 + r2 * r2 * r2) - lensVolume(r1, r2, d);
  EXPECT_NEAR(e.volume, v, 1e-13 * v);
}

TEST(MassProperties, TwoOverlappingBallsConvergeToExact) {
  const double r1 = 1.0, r2 = 0.7, d = 0.9;
  const Exact e = exactTwoBalls(r1, r2, d);
  const std::vector<BallSpec> balls{{Vec3(0, 0, 0), r1}, {Vec3(d, 0, 0), r2}};
  double previousBound = INFINITY, errAt16 = 0.0;
  for (int res : {16, 32, 64, 128}) {
    const MassProperties p = unionMassProperties(balls, res);
    const double errV = std::abs(p.volume - e.volume);
    std::printf("res %3d: volume error %.3e bound %.3e estimate %.3e leaves %ld\n", res, errV,
                p.volumeErrorBound, p.volumeErrorEstimate, p.leafCount);
    EXPECT_LE(errV, p.volumeErrorBound) << res;
    const double errI = std::max({std::abs(p.inertiaPerDensity(0, 0) - e.iAxial),
                                  std::abs(p.inertiaPerDensity(1, 1) - e.iPerp),
                                  std::abs(p.inertiaPerDensity(2, 2) - e.iPerp)});
    EXPECT_LE(errI, p.inertiaErrorBound) << res;
    EXPECT_NEAR(p.centroid.x(), e.centroid, 1e-2 / res) << res;
    if (std::isfinite(previousBound)) {
      EXPECT_NEAR(p.volumeErrorBound, 0.5 * previousBound, 0.05 * previousBound) << res;
    }
    previousBound = p.volumeErrorBound;
    if (res == 16) errAt16 = errV;
    if (res == 128) {
      EXPECT_LT(errV, errAt16 / 10.0);
      EXPECT_LT(errV / e.volume, 1e-4);
      EXPECT_LT(errI / e.iAxial, 1e-4);
      EXPECT_LT(std::abs(p.centroid.x() - e.centroid), 1e-4);
      EXPECT_LT(std::abs(p.inertiaPerDensity(0, 1)), 1e-4 * e.iAxial);
    }
  }
}

TEST(MassProperties, EqualBallsLensVolume) {
  const double r = 0.05, d = 0.06;
  const double exact = 2 * 4.0 / 3.0 * M_PI * r * r * r - lensVolume(r, r, d);
  const MassProperties p = unionMassProperties({{Vec3(0, 0, 0), r}, {Vec3(0, d, 0), r}}, 128);
  EXPECT_NEAR(p.volume, exact, 1e-4 * exact);
  EXPECT_LE(std::abs(p.volume - exact), p.volumeErrorBound);
}

TEST(MassProperties, SingleSphereIsAnalytic) {
  const RigidShape s = RigidShape::sphere(0.05, 2650.0);
  const double m = 2650.0 * 4.0 / 3.0 * M_PI * 0.05 * 0.05 * 0.05;
  EXPECT_NEAR(s.mass(), m, 1e-15 * m);
  EXPECT_NEAR(s.principalInertia().x(), 0.4 * m * 0.05 * 0.05, 1e-15 * m);
  EXPECT_NEAR(s.equivalentDiameter(), 0.1, 1e-15);
}

TEST(RigidShape, PrincipalFrameDiagonalisesInertiaAndKeepsGeometry) {
  // A bent trimer: the principal axes are not the definition axes.
  const std::vector<BallSpec> def{
      {Vec3(0, 0, 0), 0.05}, {Vec3(0.06, 0.02, 0), 0.04}, {Vec3(-0.01, 0.05, 0.03), 0.03}};
  const RigidShape s = RigidShape::clump(def, 2000.0, 64);
  const Vec3 I = s.principalInertia();
  EXPECT_LE(I.x(), I.y());
  EXPECT_LE(I.y(), I.z());
  // Re-expressed balls map back onto the definition: x_def = c + R x_principal (1e-12 m).
  for (std::size_t k = 0; k < def.size(); ++k) {
    const Vec3 back = s.centroidInDefinition() + s.principalToDefinition() * s.balls()[k].centre;
    EXPECT_LT((back - def[k].centre).norm(), 1e-12);
  }
  // Inertia of the principal-frame balls is diagonal (relative 1e-4 of the largest moment).
  const MassProperties p = unionMassProperties(s.balls(), 64);
  EXPECT_LT(p.centroid.norm(), 1e-4 * 0.05);
  EXPECT_LT(std::abs(p.inertiaPerDensity(0, 1)) * 2000.0, 1e-4 * I.z());
  EXPECT_LT(std::abs(p.inertiaPerDensity(0, 2)) * 2000.0, 1e-4 * I.z());
  EXPECT_LT(std::abs(p.inertiaPerDensity(1, 2)) * 2000.0, 1e-4 * I.z());
}
