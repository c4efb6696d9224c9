// ParticleForceModel: gathering, per-particle state, checkpointing and error handling, plus two
// physics checks through the whole model (terminal settling, added mass, history, lift).
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <sstream>

#include "armorflow/common/Error.hpp"
#include "armorflow/fluid/DragLaws.hpp"
#include "armorflow/fluid/ForceLaws.hpp"
#include "armorflow/fluid/GridDerivatives.hpp"
#include "armorflow/fluid/OptionalForceRegistry.hpp"
#include "armorflow/fluid/ParticleForceModel.hpp"

using namespace armorflow;
using namespace armorflow::fluid;

namespace {
constexpr double kPi = std::numbers::pi;

FlowField quiescent(int nx = 4, int ny = 4, int nz = 4, double h = 0.5) {
  FlowField f;
  f.grid.spacing = Vec3(h, h, h);
  f.grid.counts = {nx, ny, nz};
  f.velocity.assign(f.grid.cellCount(), Vec3::Zero());
  return f;
}
ParticleState sphere(std::uint64_t id, const Vec3& x, double d, double rho = 2650.0) {
  ParticleState p;
  p.id = id;
  p.position = x;
  p.diameter = d;
  p.volume = sphereVolume(d);
  p.density = rho;
  return p;
}

// Terminal velocity from Cd(Re) Re² = (4/3) Ar with Schiller–Naumann, by bisection on Re
// (independent of the force model).
double schillerNaumannTerminalVelocity(double d, double rhoP, double rho, double mu, double g) {
  const double ar = rho * (rhoP - rho) * g * d * d * d / (mu * mu);
  double lo = 1e-12, hi = 1e8;
  for (int i = 0; i < 300; ++i) {
    const double re = std::sqrt(lo * hi);
    const double cd = re > 1000 ? 0.44 : 24 / re * (1 + 0.15 * std::pow(re, 0.687));
    (cd * re * re < 4.0 / 3.0 * ar ? lo : hi) = re;
  }
  return std::sqrt(lo * hi) * mu / (rho * d);
}
}  // namespace

TEST(ForceModel, TerminalSettlingVelocityMatchesSchillerNaumann) {
  // m dv/dt = m g + F_fluid (buoyancy + Schiller–Naumann drag) integrated to steady state; the
  // fixed point of the explicit scheme is the exact force balance, so the terminal velocity must
  // match the independent root to 1e-6 relative. 1 mm sand (Re ≈ 180) and a 0.109 m armor stone
  // (Newton regime, where u_t = √(4 g d Δ / (3·0.44)) in closed form).
  ForceSettings s;
  s.dragLaw = "schiller_naumann";
  FlowField flow = quiescent();
  for (double d : {1e-3, 0.109}) {
    ParticleForceModel model(s);
    std::vector<ParticleState> p{sphere(1, Vec3(1, 1, 1), d)};
    const double m = 2650.0 * p[0].volume;
    const double dt = 1e-3;
    std::vector<ParticleForce> f;
    for (int n = 0; n < 20000; ++n) {
      model.compute(flow, p, n * dt, dt, f);
      p[0].velocity += dt * (flow.gravity + f[0].total / m);
    }
    const double ut = schillerNaumannTerminalVelocity(d, 2650.0, 1000.0, 1e-3, 9.81);
    EXPECT_NEAR(-p[0].velocity.z(), ut, 1e-6 * ut) << "d = " << d;
    if (d > 0.1) {
      EXPECT_NEAR(ut, std::sqrt(4 * 9.81 * d * 1.65 / (3 * 0.44)), 1e-9);
    }
    EXPECT_NEAR(f[0].buoyancy.z(), 1000.0 * p[0].volume * 9.81, 1e-12);
  }
}

TEST(ForceModel, AddedMassOfUniformlyAcceleratingSphere) {
  // v = a t in fluid at rest: F_am = −0.5 ρ V a from the second call on (backward difference of
  // a linear velocity is exact: tolerance 1e-10 relative). Fluid accelerating at a_f past a
  // sphere at rest: +0.5 ρ V a_f.
  ForceSettings s;
  s.addedMass.enabled = true;
  ParticleForceModel model(s);
  FlowField flow = quiescent();
  const double a = 2.0, dt = 1e-3;
  std::vector<ParticleState> p{sphere(5, Vec3(1, 1, 1), 0.05)};
  std::vector<ParticleForce> f;
  for (int n = 0; n < 5; ++n) {
    p[0].velocity = Vec3(a * n * dt, 0, 0);
    model.compute(flow, p, n * dt, dt, f);
    if (n == 0) {
      EXPECT_EQ(f[0].addedMass.norm(), 0.0);  // no previous velocity yet
    } else {
      EXPECT_NEAR(f[0].addedMass.x(), -0.5 * 1000 * p[0].volume * a,
                  1e-10 * 1000 * p[0].volume * a);
    }
  }
  ParticleForceModel fresh(s);
  const double af = 0.7;
  flow.dtOld = 0.01;
  flow.velocity.assign(flow.grid.cellCount(), Vec3(0, 0, 0.3));
  flow.velocityOld.assign(flow.grid.cellCount(), Vec3(0, 0, 0.3 - af * 0.01));
  p[0].velocity.setZero();
  fresh.compute(flow, p, 0.0, dt, f);
  EXPECT_NEAR(f[0].addedMass.z(), 0.5 * 1000 * p[0].volume * af, 1e-9);
}

TEST(ForceModel, HistoryForceAfterStepInFluidVelocity) {
  // Fluid steps from 0 to W at t = 0⁺ past a sphere held at rest: F_B ≈ K W / √t (0.3 % at t ≥ 100
  // h).
  ForceSettings s;
  s.history.enabled = true;
  s.history.window = 1.0;
  s.history.maxSamples = 100000;
  ParticleForceModel model(s);
  FlowField flow = quiescent();
  std::vector<ParticleState> p{sphere(9, Vec3(1, 1, 1), 1e-3)};
  std::vector<ParticleForce> f;
  const double h = 1e-4, W = 0.02;
  model.compute(flow, p, 0.0, h, f);
  flow.velocity.assign(flow.grid.cellCount(), Vec3(W, 0, 0));
  const double K = bassetCoefficient(1e-3, 1000.0, 1e-3);
  for (int n = 1; n <= 400; ++n) {
    model.compute(flow, p, n * h, h, f);
    if (n == 100 || n == 400) {
      const double exact = K * W / std::sqrt(n * h);
      EXPECT_NEAR(f[0].history.x(), exact, 3e-3 * exact) << "n = " << n;
    }
  }
  // Past the window the step is forgotten (truncated kernel): with window 10 h, zero after 12 h.
  s.history.window = 10 * h;
  ParticleForceModel shortMemory(s);
  flow.velocity.assign(flow.grid.cellCount(), Vec3::Zero());
  shortMemory.compute(flow, p, 0.0, h, f);
  flow.velocity.assign(flow.grid.cellCount(), Vec3(W, 0, 0));
  for (int n = 1; n <= 12; ++n) shortMemory.compute(flow, p, n * h, h, f);
  EXPECT_EQ(f[0].history.norm(), 0.0);
}

TEST(ForceModel, SaffmanLiftInLinearShear) {
  // u = (κ z, 0, 0) on the grid; cell vorticity by central differences is exact for a linear
  // field: ω = (0, κ, 0). A sphere at rest is lifted towards +z; value equal to the law (1e-12),
  // and C_L times it with lift.coefficient = C_L.
  ForceSettings s;
  s.lift.enabled = true;
  s.interpolation = InterpolationMethod::Trilinear;
  ParticleForceModel model(s);
  FlowField flow = quiescent(4, 4, 8, 0.1);
  const double kappa = 2.0;
  for (int k = 0; k < 8; ++k)
    for (int j = 0; j < 4; ++j)
      for (int i = 0; i < 4; ++i)
        flow.velocity[flow.grid.index(i, j, k)] =
            Vec3(kappa * flow.grid.cellCentre(i, j, k).z(), 0, 0);
  std::vector<ParticleState> p{sphere(1, Vec3(0.2, 0.2, 0.43), 1e-3)};
  std::vector<ParticleForce> f;
  model.compute(flow, p, 0.0, 1e-3, f);
  const Vec3 expected =
      saffmanMeiLiftForce(1e-3, 1000, 1e-3, Vec3(kappa * 0.43, 0, 0), Vec3(0, kappa, 0));
  EXPECT_GT(f[0].lift.z(), 0.0);
  EXPECT_NEAR((f[0].lift - expected).norm(), 0.0, 1e-12 * expected.norm());
  // lift.coefficient C_L scales the law (a fresh model: no memory of the call above).
  s.lift.coefficient = 0.37;
  ParticleForceModel scaled(s);
  scaled.compute(flow, p, 0.0, 1e-3, f);
  EXPECT_NEAR((f[0].lift - 0.37 * expected).norm(), 0.0, 1e-12 * expected.norm());
}

TEST(ForceModel, BedLiftInLinearShearOnTheGrid) {
  // u = (u0 + γ z, 0, 0): the cell velocity gradient by central differences and its trilinear
  // interpolation are exact for a linear field, so the model's bed lift on a stone at rest equals
  // Wiberg & Smith's ½ ρ C_L A (u_T² − u_B²) with u_T,B = u(z ± d/2) (1e-12), points to +z,
  // is exchanged with the fluid and is part of the total.
  ForceSettings s;
  s.bedLift.enabled = true;
  s.interpolation = InterpolationMethod::Trilinear;
  s.pressureGradient = false;
  s.buoyancy = false;
  ParticleForceModel model(s);
  FlowField flow = quiescent(4, 4, 8, 0.1);
  const double u0 = 0.3, gamma = 5.0, d = 0.109, z = 0.43;
  for (int k = 0; k < 8; ++k)
    for (int j = 0; j < 4; ++j)
      for (int i = 0; i < 4; ++i)
        flow.velocity[flow.grid.index(i, j, k)] =
            Vec3(u0 + gamma * flow.grid.cellCentre(i, j, k).z(), 0, 0);
  std::vector<ParticleState> p{sphere(1, Vec3(0.2, 0.2, z), d)};
  std::vector<ParticleForce> f;
  model.compute(flow, p, 0.0, 1e-3, f);
  const double uT = u0 + gamma * (z + d / 2), uB = u0 + gamma * (z - d / 2);
  const double expected = 0.5 * 1000 * 0.2 * 0.25 * std::numbers::pi * d * d * (uT * uT - uB * uB);
  EXPECT_NEAR(f[0].bedLift.z(), expected, 1e-12 * expected);
  EXPECT_NEAR(f[0].bedLift.x(), 0.0, 1e-12 * expected);
  EXPECT_NEAR(f[0].bedLift.y(), 0.0, 1e-12 * expected);
  EXPECT_EQ(f[0].lift, Vec3::Zero());  // Saffman–Mei stays off
  EXPECT_NEAR((f[0].total - f[0].drag - f[0].bedLift).norm(), 0.0, 1e-12 * expected);
  EXPECT_NEAR((exchangedForce(f[0]) - f[0].drag - f[0].bedLift).norm(), 0.0, 1e-12 * expected);
  // bed_lift.coefficient scales it; off, it is zero.
  s.bedLift.coefficient = 0.05;
  ParticleForceModel quarter(s);
  quarter.compute(flow, p, 0.0, 1e-3, f);
  EXPECT_NEAR(f[0].bedLift.z(), 0.25 * expected, 1e-12 * expected);
  s.bedLift.enabled = false;
  ParticleForceModel off(s);
  off.compute(flow, p, 0.0, 1e-3, f);
  EXPECT_EQ(f[0].bedLift, Vec3::Zero());
  // With the Saffman-Mei lift on too, its vorticity comes from the bed lift's gradient: the lift
  // is bit for bit the one the lift alone gives (the field differenced once, not twice).
  s.lift.enabled = true;
  ParticleForceModel liftOnly(s);
  liftOnly.compute(flow, p, 0.0, 1e-3, f);
  const Vec3 saffman = f[0].lift;
  ASSERT_GT(saffman.norm(), 0.0);
  s.bedLift.enabled = true;
  ParticleForceModel both(s);
  both.compute(flow, p, 0.0, 1e-3, f);
  EXPECT_EQ(f[0].lift, saffman);
  EXPECT_NEAR(f[0].bedLift.z(), 0.25 * expected, 1e-12 * expected);
}

TEST(GridDerivatives, VorticityFromTheGradientIsTheDifferencedCurl) {
  // u = (y², x z, x y): curl u = (x − x, 0 − y, z − 2y) = (0, −y, z − 2y). Central differences are
  // exact for a quadratic field, so interior cells match it (1e-12); the curl of the differenced
  // gradient is the differenced curl bit for bit in every cell, boundary cells included.
  FlowField flow = quiescent(5, 6, 7, 0.1);
  for (int k = 0; k < 7; ++k)
    for (int j = 0; j < 6; ++j)
      for (int i = 0; i < 5; ++i) {
        const Vec3 x = flow.grid.cellCentre(i, j, k);
        flow.velocity[flow.grid.index(i, j, k)] = Vec3(x.y() * x.y(), x.x() * x.z(), x.x() * x.y());
      }
  const auto direct = cellVorticity(flow.grid, flow.velocity);
  const auto fromGradient = cellVorticity(cellVelocityGradient(flow.grid, flow.velocity));
  ASSERT_EQ(fromGradient.size(), direct.size());
  for (std::size_t n = 0; n < direct.size(); ++n) EXPECT_EQ(fromGradient[n], direct[n]) << n;
  for (int k = 1; k < 6; ++k)
    for (int j = 1; j < 5; ++j)
      for (int i = 1; i < 4; ++i) {
        const Vec3 x = flow.grid.cellCentre(i, j, k);
        const Vec3 w = direct[flow.grid.index(i, j, k)];
        EXPECT_NEAR((w - Vec3(0, -x.y(), x.z() - 2 * x.y())).norm(), 0.0, 1e-12);
      }
}

TEST(ForceModel, PressureGradientFromPressureField) {
  // Linear dynamic pressure p = −G x: the differenced gradient is exact; F = V G (x-direction).
  ForceSettings s;
  ParticleForceModel model(s);
  FlowField flow = quiescent();
  const double G = 250.0;
  flow.pressure.resize(flow.grid.cellCount());
  for (int k = 0; k < 4; ++k)
    for (int j = 0; j < 4; ++j)
      for (int i = 0; i < 4; ++i)
        flow.pressure[flow.grid.index(i, j, k)] = -G * flow.grid.cellCentre(i, j, k).x();
  std::vector<ParticleState> p{sphere(1, Vec3(1.1, 1, 1), 0.1)};
  std::vector<ParticleForce> f;
  model.compute(flow, p, 0.0, 1e-3, f);
  EXPECT_NEAR(f[0].pressureGradient.x(), G * p[0].volume, 1e-12);
  flow.pressureGradient.assign(flow.grid.cellCount(), Vec3(-G, 0, 0));  // given gradient wins
  flow.pressure.assign(flow.grid.cellCount(), 0.0);
  model.compute(flow, p, 0.1, 1e-3, f);
  EXPECT_NEAR(f[0].pressureGradient.x(), G * p[0].volume, 1e-12);
  EXPECT_NEAR(f[0].total.x(), f[0].pressureGradient.x(), 1e-12);
}

TEST(ForceModel, CentreAndTrilinearInterpolation) {
  // Linear field u_x = x: trilinear reproduces it inside the band of cell centres; centre gives
  // the cell value. Drag law Stokes (linear in slip) so F/β_p is the interpolated velocity.
  FlowField flow = quiescent(4, 1, 1, 1.0);
  for (int i = 0; i < 4; ++i)
    flow.velocity[static_cast<std::size_t>(i)] = Vec3(flow.grid.cellCentre(i, 0, 0).x(), 0, 0);
  std::vector<ParticleState> p{sphere(1, Vec3(1.8, 0.5, 0.5), 1e-3),
                               sphere(2, Vec3(0.2, 0.5, 0.5), 1e-3)};
  std::vector<ParticleForce> f;
  ForceSettings s;
  s.dragLaw = "stokes";
  s.interpolation = InterpolationMethod::Trilinear;
  ParticleForceModel tri(s);
  tri.compute(flow, p, 0.0, 1e-3, f);
  EXPECT_NEAR(f[0].drag.x() / f[0].dragCoefficient, 1.8, 1e-12);
  EXPECT_NEAR(f[1].drag.x() / f[1].dragCoefficient, 0.5, 1e-12);  // clamped at the boundary
  s.interpolation = InterpolationMethod::Centre;
  ParticleForceModel centre(s);
  centre.compute(flow, p, 0.0, 1e-3, f);
  EXPECT_NEAR(f[0].drag.x() / f[0].dragCoefficient, 1.5, 1e-12);
}

TEST(ForceModel, PorosityIsClampedAndCounted) {
  ForceSettings s;
  s.minPorosity = 0.3;
  ParticleForceModel model(s);
  FlowField flow = quiescent();
  flow.velocity.assign(flow.grid.cellCount(), Vec3(0.5, 0, 0));
  flow.porosity.assign(flow.grid.cellCount(), 0.1);
  std::vector<ParticleState> p{sphere(1, Vec3(1, 1, 1), 0.05)};
  std::vector<ParticleForce> f;
  model.compute(flow, p, 0.0, 1e-3, f);
  EXPECT_EQ(model.lastStats().porosityClamped, 1u);
  EXPECT_DOUBLE_EQ(model.lastStats().minPorositySeen, 0.1);
  EXPECT_DOUBLE_EQ(f[0].drag.x(), diFeliceDragForce(0.3, 0.05, 1000, 1e-3, Vec3(0.5, 0, 0)).x());
  flow.porosity.assign(flow.grid.cellCount(), -0.01);
  try {
    model.compute(flow, p, 0.5, 1e-3, f);
    FAIL();
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), ExitCode::Numerical);
    EXPECT_NE(std::string(e.what()).find("porosity"), std::string::npos) << e.what();
  }
}

TEST(ForceModel, OutsideGridGetsZeroForceAndIsCounted) {
  ParticleForceModel model(ForceSettings{});
  FlowField flow = quiescent();
  std::vector<ParticleState> p{sphere(1, Vec3(1, 1, 1), 0.05), sphere(2, Vec3(1, 1, 5), 0.05)};
  std::vector<ParticleForce> f;
  const long before = model.logger().warningCount();
  model.compute(flow, p, 0.0, 1e-3, f);
  EXPECT_FALSE(f[0].outsideGrid);
  EXPECT_TRUE(f[1].outsideGrid);
  EXPECT_EQ(f[1].total.norm(), 0.0);
  EXPECT_EQ(f[1].buoyancy.norm(), 0.0);
  EXPECT_EQ(model.lastStats().outsideGrid, 1u);
  EXPECT_EQ(model.logger().warningCount(), before + 1);
}

TEST(ForceModel, NonFiniteInputNamesParticleQuantityAndTime) {
  ParticleForceModel model(ForceSettings{});
  FlowField flow = quiescent();
  std::vector<ParticleState> p{sphere(42, Vec3(1, 1, 1), 0.05)};
  std::vector<ParticleForce> f;
  p[0].velocity.y() = std::nan("");
  try {
    model.compute(flow, p, 2.5, 1e-3, f);
    FAIL();
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), ExitCode::Numerical);
    const std::string m = e.what();
    EXPECT_NE(m.find("particle 42"), std::string::npos) << m;
    EXPECT_NE(m.find("velocity"), std::string::npos) << m;
    EXPECT_NE(m.find("t = 2.5"), std::string::npos) << m;
  }
  p[0].velocity.setZero();
  flow.velocity[flow.grid.index(2, 2, 2)].x() = INFINITY;
  try {
    model.compute(flow, p, 3.0, 1e-3, f);
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("fluid velocity"), std::string::npos) << e.what();
  }
  flow.velocity.resize(3);
  EXPECT_THROW(model.compute(flow, p, 3.0, 1e-3, f), Error);
}

namespace {
ForceSettings statefulSettings() {
  ForceSettings s;
  s.addedMass.enabled = true;
  s.history.enabled = true;
  s.history.maxSamples = 7;
  s.turbulentDispersion.enabled = true;
  s.turbulentDispersion.correlationTime = 0.003;
  s.lift.enabled = true;
  s.wallCorrection.enabled = true;
  s.wallCorrection.walls.push_back({Vec3::Zero(), Vec3::UnitZ()});
  s.rotationalDrag.enabled = true;
  s.interpolation = InterpolationMethod::Trilinear;
  return s;
}
FlowField shearWithK() {
  FlowField flow = quiescent(4, 4, 4, 0.5);
  flow.k.assign(flow.grid.cellCount(), 0.02);
  for (int k = 0; k < 4; ++k)
    for (int j = 0; j < 4; ++j)
      for (int i = 0; i < 4; ++i)
        flow.velocity[flow.grid.index(i, j, k)] = Vec3(0.8 * (k + 0.5) * 0.5, 0.05 * j, 0);
  return flow;
}
std::vector<ParticleState> movingParticles(int step) {
  std::vector<ParticleState> p;
  for (int i = 0; i < 5; ++i) {
    p.push_back(sphere(100 + static_cast<std::uint64_t>(i), Vec3(0.3 + 0.3 * i, 1.0, 0.1 + 0.2 * i),
                       0.05 + 0.01 * i));
    p.back().velocity = Vec3(0.1 * std::sin(0.3 * step + i), 0.0, 0.05 * std::cos(0.2 * step));
    p.back().angularVelocity = Vec3(0, 0.5 * i, 0);
  }
  return p;
}
void expectBitEqual(const std::vector<ParticleForce>& a, const std::vector<ParticleForce>& b) {
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t i = 0; i < a.size(); ++i) {
    EXPECT_EQ(a[i].total, b[i].total);
    EXPECT_EQ(a[i].history, b[i].history);
    EXPECT_EQ(a[i].turbulent, b[i].turbulent);
    EXPECT_EQ(a[i].addedMass, b[i].addedMass);
    EXPECT_EQ(a[i].torque, b[i].torque);
  }
}
}  // namespace

TEST(ForceModel, SaveRestoreIsBitForBit) {
  const FlowField flow = shearWithK();
  const double dt = 1e-3;
  ParticleForceModel a(statefulSettings());
  std::vector<ParticleForce> fa, fb;
  std::stringstream checkpoint;
  for (int n = 0; n < 6; ++n) a.compute(flow, movingParticles(n), n * dt, dt, fa);
  a.save(checkpoint);
  ParticleForceModel b(statefulSettings());
  b.restore(checkpoint);
  for (int n = 6; n < 15; ++n) {
    a.compute(flow, movingParticles(n), n * dt, dt, fa);
    b.compute(flow, movingParticles(n), n * dt, dt, fb);
    expectBitEqual(fa, fb);
    EXPECT_NE(fa[2].turbulent.norm(), 0.0);
    EXPECT_NE(fa[2].history.norm(), 0.0);
  }
  std::stringstream sa, sb;
  a.save(sa);
  b.save(sb);
  EXPECT_EQ(sa.str(), sb.str());
  std::stringstream junk("not a checkpoint");
  EXPECT_THROW(b.restore(junk), Error);
}

TEST(ForceModel, RepeatedEvaluationAtSameTimeDoesNotAdvanceState) {
  const FlowField flow = shearWithK();
  const double dt = 1e-3;
  ParticleForceModel once(statefulSettings()), twice(statefulSettings());
  std::vector<ParticleForce> f1, f2;
  for (int n = 0; n < 5; ++n) {
    once.compute(flow, movingParticles(n), n * dt, dt, f1);
    twice.compute(flow, movingParticles(n + 1), n * dt, dt, f2);  // a first, different iterate
    twice.compute(flow, movingParticles(n), n * dt, dt, f2);
    expectBitEqual(f1, f2);
  }
  std::stringstream s1, s2;
  once.save(s1);
  twice.save(s2);
  EXPECT_EQ(s1.str(), s2.str());
}

TEST(ForceModel, TurbulentFluctuationStatistics) {
  // Stokes drag (linear), fluid at rest, k = 1.5 m²/s² → σ = 1 m/s: turbulent/β_p = u' has zero
  // mean and unit variance per component over 3000 particles (tolerance 0.08 ≈ 4 standard errors).
  ForceSettings s;
  s.dragLaw = "stokes";
  s.turbulentDispersion.enabled = true;
  ParticleForceModel model(s);
  FlowField flow = quiescent();
  flow.k.assign(flow.grid.cellCount(), 1.5);
  std::vector<ParticleState> p;
  for (std::uint64_t i = 0; i < 3000; ++i) p.push_back(sphere(i, Vec3(1, 1, 1), 1e-3));
  std::vector<ParticleForce> f;
  model.compute(flow, p, 0.0, 1e-3, f);
  Vec3 mean = Vec3::Zero(), var = Vec3::Zero();
  for (const auto& x : f) {
    const Vec3 u = x.turbulent / x.dragCoefficient;
    mean += u / 3000.0;
    var += u.cwiseProduct(u) / 3000.0;
  }
  for (int c = 0; c < 3; ++c) {
    EXPECT_NEAR(mean[c], 0.0, 0.08);
    EXPECT_NEAR(var[c], 1.0, 0.08);
  }
}

TEST(ForceModel, TurbulentFluctuationFilteredByAdmittance) {
  // As above with admittance = vickery: k = 1.5 m²/s², ε chosen so that L = C_mu^{3/4} k^{3/2}/ε
  // = 0.05 m; spheres of d = 0.1 m: x = √(π/4) d / L = 1.772, so the variance per component is
  // R(1.772) (tol 8 % relative ≈ 4 standard errors of 3000 samples).
  ForceSettings s;
  s.dragLaw = "stokes";
  s.turbulentDispersion.enabled = true;
  s.turbulentDispersion.admittance = Admittance::Vickery;
  ParticleForceModel model(s);
  FlowField flow = quiescent();
  flow.k.assign(flow.grid.cellCount(), 1.5);
  const double L = 0.05, eps = std::pow(0.09, 0.75) * std::pow(1.5, 1.5) / L;
  flow.epsilon.assign(flow.grid.cellCount(), eps);
  std::vector<ParticleState> p;
  for (std::uint64_t i = 0; i < 3000; ++i) p.push_back(sphere(i, Vec3(1, 1, 1), 0.1));
  std::vector<ParticleForce> f;
  model.compute(flow, p, 0.0, 1e-3, f);
  const double R = admittanceVarianceFactor(std::sqrt(kPi / 4) * 0.1 / L);
  EXPECT_GT(R, 0.2);
  EXPECT_LT(R, 0.8);
  Vec3 var = Vec3::Zero();
  for (const auto& x : f) {
    const Vec3 u = x.turbulent / x.dragCoefficient;
    var += u.cwiseProduct(u) / 3000.0;
  }
  for (int c = 0; c < 3; ++c) EXPECT_NEAR(var[c] / R, 1.0, 0.08);
}

TEST(ForceModel, AdmittanceWithoutDissipationFieldIsRefused) {
  ForceSettings s;
  s.turbulentDispersion.enabled = true;
  s.turbulentDispersion.admittance = Admittance::Vickery;
  ParticleForceModel model(s);
  FlowField flow = quiescent();
  flow.k.assign(flow.grid.cellCount(), 1.5);
  std::vector<ParticleState> p{sphere(1, Vec3(1, 1, 1), 0.1)};
  std::vector<ParticleForce> f;
  try {
    model.compute(flow, p, 0.0, 1e-3, f);
    FAIL() << "expected a refusal";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("turbulent_dispersion.admittance = vickery"),
              std::string::npos)
        << e.what();
    EXPECT_NE(std::string(e.what()).find("epsilon"), std::string::npos) << e.what();
  }
}

TEST(ForceModel, WallCorrectionMultipliesStokesDrag) {
  // Sphere at h = 2a above the wall z = 0, fluid moving along x and towards the wall:
  // drag_x = λ∥ β w_x, drag_z = λ⊥ β w_z (tol 1e-12 relative).
  ForceSettings s;
  s.dragLaw = "stokes";
  s.wallCorrection.enabled = true;
  s.wallCorrection.walls.push_back({Vec3::Zero(), Vec3(0, 0, 2)});
  ParticleForceModel model(s);
  FlowField flow = quiescent();
  flow.velocity.assign(flow.grid.cellCount(), Vec3(0.01, 0, -0.002));
  std::vector<ParticleState> p{sphere(1, Vec3(1, 1, 0.02), 0.02)};
  std::vector<ParticleForce> f;
  model.compute(flow, p, 0.0, 1e-3, f);
  const double beta = 3 * kPi * 1e-3 * 0.02;
  EXPECT_NEAR(f[0].drag.x(), faxenParallelFactor(2.0) * beta * 0.01, 1e-12 * beta * 0.01);
  EXPECT_NEAR(f[0].drag.z(), -brennerNormalFactor(2.0) * beta * 0.002, 1e-12 * beta * 0.002);
}

TEST(ForceModel, CorrectionFactorScalesDragOnly) {
  ForceSettings s;
  s.dragCorrectionFactor = 1.7;
  ParticleForceModel scaled(s);
  ParticleForceModel plain(ForceSettings{});
  FlowField flow = quiescent();
  flow.velocity.assign(flow.grid.cellCount(), Vec3(1.2, 0, 0));
  std::vector<ParticleState> p{sphere(1, Vec3(1, 1, 1), 0.109)};
  std::vector<ParticleForce> a, b;
  scaled.compute(flow, p, 0.0, 1e-3, a);
  plain.compute(flow, p, 0.0, 1e-3, b);
  EXPECT_NEAR(a[0].drag.x(), 1.7 * b[0].drag.x(), 1e-12 * b[0].drag.x());
  EXPECT_EQ(a[0].buoyancy, b[0].buoyancy);
}

TEST(OptionalForceRegistry, NamesAndToggles) {
  const auto names = optionalForceNames();
  for (const char* n : {"lift", "bed_lift", "added_mass", "history", "wall_correction",
                        "turbulent_dispersion", "rotational_drag"})
    EXPECT_NE(std::find(names.begin(), names.end(), n), names.end()) << n;
  ForceSettings s;
  setOptionalForceEnabled(s, "history", true);
  EXPECT_TRUE(s.history.enabled);
  try {
    setOptionalForceEnabled(s, "magnus", true);
    FAIL();
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), ExitCode::Config);
    EXPECT_NE(std::string(e.what()).find("turbulent_dispersion"), std::string::npos);
  }
}
