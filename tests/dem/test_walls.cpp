// Walls: closest points of a convex polygon (face, edge, vertex; exact to 1e-15), refused
// polygons, a sphere resting on a triangle (static overlap m g / k_n to 1e-6 relative) and a
// frictionless bounce on a triangle's edge, whose impulse points along the edge normal through
// the ball centre (within 1e-2 rad:
// the normal turns by ~δ/r ≈ 5e-3 rad while the ball rolls over the edge).
#include <gtest/gtest.h>

#include <cmath>

#include "armorflow/common/Error.hpp"
#include "armorflow/dem/ContactModelRegistry.hpp"
#include "armorflow/dem/Scene.hpp"

using namespace armorflow::dem;

TEST(PolygonWall, ClosestPointOnFaceEdgeAndVertex) {
  const PolygonWall t({Vec3(0, 0, 0), Vec3(1, 0, 0), Vec3(0, 1, 0)});
  EXPECT_LT((t.closestPoint(Vec3(0.2, 0.2, 0.5)) - Vec3(0.2, 0.2, 0)).norm(), 1e-15);
  EXPECT_LT((t.closestPoint(Vec3(0.5, -0.5, 0.3)) - Vec3(0.5, 0, 0)).norm(), 1e-15);
  EXPECT_LT((t.closestPoint(Vec3(2.0, -1.0, -0.3)) - Vec3(1, 0, 0)).norm(), 1e-15);
  EXPECT_LT((t.closestPoint(Vec3(1.0, 1.0, 0.0)) - Vec3(0.5, 0.5, 0)).norm(), 1e-15);
  EXPECT_NEAR(t.normal().z(), 1.0, 1e-15);
}

TEST(PolygonWall, RefusesBadPolygons) {
  EXPECT_THROW(PolygonWall({Vec3(0, 0, 0), Vec3(1, 0, 0)}), armorflow::Error);
  EXPECT_THROW(PolygonWall({Vec3(0, 0, 0), Vec3(1, 0, 0), Vec3(2, 0, 0)}), armorflow::Error);
  EXPECT_THROW(PolygonWall({Vec3(0, 0, 0), Vec3(1, 0, 0), Vec3(1, 1, 0.5), Vec3(0, 1, 0)}),
               armorflow::Error);  // not planar
  EXPECT_THROW(PolygonWall({Vec3(0, 0, 0), Vec3(2, 0, 0), Vec3(1, 0.2, 0), Vec3(1, 1, 0)}),
               armorflow::Error);  // not convex
}

TEST(PolygonWall, SphereRestsOnATriangleFace) {
  Scene s;
  const ContactParams p{1e4, 1e4, 0.5, 0.5, 0.5, 0.0};
  s.setContactModel(makeContactModel("linear", p, p, false));
  s.setTimeStep(2e-5);
  // A tilted triangle: normal (0, −sin a, cos a); gravity along −z; μ = 0.5 > tan a holds it.
  const double a = 0.2;
  const Vec3 n(0, -std::sin(a), std::cos(a));
  const Vec3 u(1, 0, 0), v = n.cross(u);
  s.addPolygon({-u - v, u - v, v * 2.0});
  const double r = 0.005;
  s.addSphere(n * (r - 1e-6), r, 2500.0);
  s.advance(25000);
  const double m = s.bodies().mass[0];
  const double d = r - s.bodies().position[0].dot(n);  // overlap
  EXPECT_NEAR(d, m * 9.81 * std::cos(a) / 1e4, 1e-6 * d);
}

TEST(PolygonWall, FrictionlessEdgeBounceIsAlongEdgeNormal) {
  Scene s;
  s.setGravity(Vec3::Zero());
  const ContactParams p{1e4, 1e4, 0.0, 0.2, 0.2, 0.0};
  s.setContactModel(makeContactModel("linear", p, p, false));
  s.setTimeStep(5e-6);
  s.addPolygon({Vec3(-1, 0, 0), Vec3(1, 0, 0), Vec3(1, 1, 0), Vec3(-1, 1, 0)});  // edge y = 0
  const double r = 0.005;
  // Centre beyond the edge (y < 0) and above the face: the contact is with the edge y = 0, z = 0
  // at normal (0, −0.6, 0.8) when the ball touches it.
  const Vec3 n(0, -0.6, 0.8);
  const Vec3 v0(0, 0, -0.1);
  s.addSphere(n * r + Vec3(0, 0, 0.002), r, 2500.0, v0);
  s.advance(10000);  // contact at ≈ 0.02 s, lasting ≈ 1 ms
  const Vec3 dv = s.bodies().velocity[0] - v0;
  ASSERT_GT(dv.norm(), 0.05);
  EXPECT_LT(std::acos(std::clamp(dv.normalized().dot(n), -1.0, 1.0)), 1e-2);
  EXPECT_LT(std::abs(s.bodies().velocity[0].x()), 1e-15);
}
