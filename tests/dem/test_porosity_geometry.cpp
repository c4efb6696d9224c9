// Closed-form sphere–box, cap and lens volumes against analytic values and an independent
// numerical integration.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <random>

#include "armorflow/dem/PorosityGeometry.hpp"

using armorflow::dem::sphereBoxVolume;
using armorflow::dem::sphereCapVolume;
using armorflow::dem::sphereSphereOverlapVolume;
using armorflow::dem::unitBallCornerVolume;
using Eigen::Vector3d;

namespace {
constexpr double kPi = std::numbers::pi;
double ballVolume(double r) { return 4.0 / 3.0 * kPi * r * r * r; }

// Independent reference: midpoint rule in (x, y) of the z-chord of the ball clipped to the box.
double numericSphereBox(const Vector3d& c, double r, Vector3d lo, const Vector3d& hi, int n) {
  for (int d = 0; d < 2; ++d) lo[d] = std::max(lo[d], c[d] - r);
  Vector3d up = hi;
  for (int d = 0; d < 2; ++d) up[d] = std::min(hi[d], c[d] + r);
  double sum = 0.0;
  const double hx = (up.x() - lo.x()) / n, hy = (up.y() - lo.y()) / n;
  for (int i = 0; i < n; ++i) {
    const double x = lo.x() + (i + 0.5) * hx;
    for (int j = 0; j < n; ++j) {
      const double y = lo.y() + (j + 0.5) * hy;
      const double rho2 = (x - c.x()) * (x - c.x()) + (y - c.y()) * (y - c.y());
      if (rho2 >= r * r) continue;
      const double h = std::sqrt(r * r - rho2);
      sum += std::max(0.0, std::min(hi.z(), c.z() + h) - std::max(lo.z(), c.z() - h));
    }
  }
  return sum * hx * hy;
}
}  // namespace

// Analytic: a ball wholly inside the box has 4/3 π r³ (relative tolerance 1e-14).
TEST(PorosityGeometry, BallInsideBoxIsWholeVolume) {
  const double r = 0.0545;
  EXPECT_NEAR(sphereBoxVolume(Vector3d(0.3, 0.2, 0.1), r, Vector3d(0, 0, 0), Vector3d(1, 1, 1)),
              ballVolume(r), 1e-14 * ballVolume(r));
}

// Analytic: a box cut through the ball at distance d leaves the cap π h² (3r − h)/3 on one side
// and the rest on the other (relative tolerance 1e-12).
TEST(PorosityGeometry, PlaneCutGivesCaps) {
  const double r = 0.3;
  const Vector3d c(0.5, 0.5, 0.5);
  for (double d : {-0.29, -0.2, -0.05, 0.0, 0.1, 0.25}) {
    const double cap = sphereCapVolume(r, d);
    for (int axis = 0; axis < 3; ++axis) {
      Vector3d lo(-1, -1, -1), hi(2, 2, 2);
      lo[axis] = c[axis] + d;
      EXPECT_NEAR(sphereBoxVolume(c, r, lo, hi), cap, 1e-12 * ballVolume(r)) << d << " " << axis;
      hi[axis] = c[axis] + d;
      lo[axis] = -1;
      EXPECT_NEAR(sphereBoxVolume(c, r, lo, hi), ballVolume(r) - cap, 1e-12 * ballVolume(r));
    }
  }
}

// Analytic by symmetry: centre on a box face, edge and corner gives 1/2, 1/4, 1/8 of the ball.
TEST(PorosityGeometry, CentreOnFaceEdgeCorner) {
  const double r = 0.2, v = ballVolume(r);
  const Vector3d c(1, 1, 1);
  EXPECT_NEAR(sphereBoxVolume(c, r, Vector3d(1, 0, 0), Vector3d(2, 2, 2)), v / 2, 1e-14);
  EXPECT_NEAR(sphereBoxVolume(c, r, Vector3d(1, 1, 0), Vector3d(2, 2, 2)), v / 4, 1e-14);
  EXPECT_NEAR(sphereBoxVolume(c, r, Vector3d(1, 1, 1), Vector3d(2, 2, 2)), v / 8, 1e-14);
  EXPECT_NEAR(unitBallCornerVolume(0, 0, 0), kPi / 6, 1e-15);
}

// Against the numerical reference for balls cut by two and three faces; the 2000² midpoint rule
// is accurate to ~1e-7 relative, tolerance 1e-6 of the ball volume.
TEST(PorosityGeometry, CornerCutsMatchNumericalIntegration) {
  const double r = 0.05;
  struct Case {
    Vector3d c, lo, hi;
  };
  const Case cases[] = {
      {Vector3d(0.02, 0.03, 0.5), Vector3d(0, 0, 0), Vector3d(1, 1, 1)},           // 2 faces
      {Vector3d(0.02, 0.03, 0.01), Vector3d(0, 0, 0), Vector3d(1, 1, 1)},          // 3 faces
      {Vector3d(0.01, -0.02, 0.035), Vector3d(0, 0, 0), Vector3d(0.05, 0.04, 1)},  // 5 faces
      {Vector3d(0.5, 0.5, 0.5), Vector3d(0.47, 0.46, 0.48), Vector3d(0.52, 0.51, 0.55)},
  };
  for (const auto& k : cases) {
    const double exact = sphereBoxVolume(k.c, r, k.lo, k.hi);
    const double num = numericSphereBox(k.c, r, k.lo, k.hi, 2000);
    EXPECT_NEAR(exact, num, 1e-6 * ballVolume(r)) << k.c.transpose();
  }
}

// Partition: the volumes in the cells of a grid that covers the ball sum to the whole ball
// (relative tolerance 1e-12), for random centres and radii.
TEST(PorosityGeometry, CellVolumesSumToBall) {
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  for (int t = 0; t < 50; ++t) {
    const double r = 0.05 + 0.4 * u(rng);
    const Vector3d c(u(rng), u(rng), u(rng));
    const double h = 0.13 + 0.3 * u(rng);
    double sum = 0.0;
    for (int i = -6; i < 12; ++i)
      for (int j = -6; j < 12; ++j)
        for (int k = -6; k < 12; ++k)
          sum += sphereBoxVolume(c, r, Vector3d(i, j, k) * h, Vector3d(i + 1, j + 1, k + 1) * h);
    EXPECT_NEAR(sum, ballVolume(r), 1e-12 * ballVolume(r));
  }
}

// Analytic lens volume: two unit balls at distance 1 share 5π/12; touching share 0; nested: the
// smaller ball.
TEST(PorosityGeometry, LensVolume) {
  EXPECT_NEAR(sphereSphereOverlapVolume(1, 1, 1), 5 * kPi / 12, 1e-14);
  EXPECT_EQ(sphereSphereOverlapVolume(1, 1, 2), 0.0);
  EXPECT_NEAR(sphereSphereOverlapVolume(1, 0.5, 0.2), ballVolume(0.5), 1e-14);
}
