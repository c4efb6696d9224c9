// An undamped, frictionless system of 27 spheres bouncing in a box under gravity conserves its
// energy: kinetic + potential + elastic (½ k_n δ² per contact). Velocity Verlet is symplectic, so
// the error stays bounded, O((ω Δt)²); with Δt = 0.05 sqrt(m/k) the relative error stays < 2e-3
// over 50 000 steps (hundreds of collisions). A single undamped bounce returns to its height
// within 1e-3.
#include <gtest/gtest.h>

#include <cmath>

#include "armorflow/dem/ContactModelRegistry.hpp"
#include "armorflow/dem/Scene.hpp"

using namespace armorflow::dem;

namespace {
constexpr double kR = 0.005, kRho = 2500.0, kK = 1e4, kG = 9.81, kL = 0.05;

double totalEnergy(const Scene& s) {
  const auto& b = s.bodies();
  double e = 0.0;
  for (std::size_t i = 0; i < b.size(); ++i) {
    e += 0.5 * b.mass[i] * b.velocity[i].squaredNorm();
    e += 0.5 * b.angularVelocity[i].dot(b.angularMomentum[i]);
    e += b.mass[i] * kG * b.position[i].z();
    for (std::size_t j = i + 1; j < b.size(); ++j) {
      const double d = 2 * kR - (b.position[i] - b.position[j]).norm();
      if (d > 0) e += 0.5 * kK * d * d;
    }
    for (std::size_t w = 0; w < s.walls().size(); ++w) {
      const double d = kR - s.walls().proximity(w, b.position[i]).distance;
      if (d > 0) e += 0.5 * kK * d * d;
    }
  }
  return e;
}
}  // namespace

TEST(Energy, UndampedFrictionlessBoxConservesEnergy) {
  Scene s;
  s.setGravity(Vec3(0, 0, -kG));
  const ContactParams p{kK, kK, 0.0, 0.0, 0.0, 0.0};
  s.setContactModel(makeContactModel("linear", p, p, false));
  s.setSkin(0.001);
  const double m = kRho * 4.0 / 3.0 * M_PI * kR * kR * kR;
  s.setTimeStep(0.05 * std::sqrt(m / kK));
  s.addPlane(Vec3(0, 0, 0), Vec3(0, 0, 1));
  s.addPlane(Vec3(0, 0, 0), Vec3(1, 0, 0));
  s.addPlane(Vec3(kL, 0, 0), Vec3(-1, 0, 0));
  s.addPlane(Vec3(0, 0, 0), Vec3(0, 1, 0));
  s.addPlane(Vec3(0, kL, 0), Vec3(0, -1, 0));
  int n = 0;
  for (int k = 0; k < 3; ++k)
    for (int j = 0; j < 3; ++j)
      for (int i = 0; i < 3; ++i, ++n) {
        const Vec3 v(0.1 * std::sin(1.0 + n), 0.1 * std::cos(2.0 * n), 0.05 * std::sin(3.0 * n));
        s.addSphere(Vec3(0.01 + 0.015 * i, 0.01 + 0.015 * j, 0.01 + 0.015 * k), kR, kRho, v);
      }
  const double e0 = totalEnergy(s);
  double worst = 0.0;
  long contacts = 0;
  for (int k = 0; k < 500; ++k) {
    s.advance(100);
    worst = std::max(worst, std::abs(totalEnergy(s) - e0) / e0);
    contacts += s.lastContacts().contacts + s.lastContacts().wallContacts;
  }
  EXPECT_GT(contacts, 500);  // it really collides
  EXPECT_LT(worst, 2e-3);
}

TEST(Energy, UndampedBounceReturnsToItsHeight) {
  Scene s;
  s.setGravity(Vec3(0, 0, -kG));
  const ContactParams p{kK, kK, 0.0, 0.0, 0.0, 0.0};
  s.setContactModel(makeContactModel("linear", p, p, false));
  const double m = kRho * 4.0 / 3.0 * M_PI * kR * kR * kR;
  s.setTimeStep(0.02 * std::sqrt(m / kK));
  s.addPlane(Vec3::Zero(), Vec3(0, 0, 1));
  const double h0 = 0.02;
  s.addSphere(Vec3(0, 0, h0), kR, kRho);
  double zmax = 0.0;
  bool bounced = false;
  for (int k = 0; k < 20000; ++k) {
    s.advance(5);
    const double z = s.bodies().position[0].z(), vz = s.bodies().velocity[0].z();
    if (z < 1.1 * kR) bounced = true;
    if (bounced && vz > 0) zmax = std::max(zmax, z);
    if (bounced && vz < 0 && zmax > 0) break;
  }
  EXPECT_NEAR(zmax, h0, 1e-3 * h0);
}
