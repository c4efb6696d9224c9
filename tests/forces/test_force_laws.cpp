// Non-drag force laws against analytic results. Tolerances stated per check.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <vector>

#include "armorflow/fluid/DragLaws.hpp"
#include "armorflow/fluid/ForceLaws.hpp"

using namespace armorflow;
using namespace armorflow::fluid;

namespace {
constexpr double kRho = 1000.0, kMu = 1e-3;
constexpr double kPi = std::numbers::pi;
}  // namespace

TEST(PressureAndBuoyancy, Definitions) {
  const double v = 2e-3;
  const Vec3 f = pressureGradientForce(v, Vec3(100.0, 0.0, -50.0));
  EXPECT_DOUBLE_EQ(f.x(), -0.2);
  EXPECT_DOUBLE_EQ(f.z(), 0.1);
  // Archimedes: weight of the displaced water, upwards.
  const Vec3 b = buoyancyForce(v, kRho, Vec3(0, 0, -9.81));
  EXPECT_DOUBLE_EQ(b.z(), kRho * v * 9.81);
}

TEST(SaffmanMeiLift, SaffmanLimitAndDirection) {
  // Saffman (1965): F = 6.46 μ a² V √(κ/ν) for a sphere of radius a lagging a shear flow of rate κ
  // by V; Mei's correction → 1 as Re_p → 0. Shear u = (κ z, 0, 0): ω = (0, κ, 0); a particle
  // slower than the fluid (w along +x) is lifted towards +z (the faster fluid).
  const double d = 1e-4, a = d / 2, kappa = 10.0, V = 1e-7;  // Re_p = 1e-5
  const Vec3 f = saffmanMeiLiftForce(d, kRho, kMu, Vec3(V, 0, 0), Vec3(0, kappa, 0));
  const double saffman = 6.46 * kMu * a * a * V * std::sqrt(kappa / (kMu / kRho));
  // 1.615 = 6.46/4 exactly; at Re_p = 1e-5, β = 5000 Mei's C = 1 + 2.2e-5: tolerance 1e-4.
  EXPECT_NEAR(f.z(), saffman, 1e-4 * saffman);
  EXPECT_GT(f.z(), 0.0);
  EXPECT_NEAR(f.x(), 0.0, 1e-30);
  EXPECT_NEAR(f.y(), 0.0, 1e-30);
  // A particle faster than the fluid is pushed the other way.
  EXPECT_LT(saffmanMeiLiftForce(d, kRho, kMu, Vec3(-V, 0, 0), Vec3(0, kappa, 0)).z(), 0.0);
  // No shear or no slip: no lift.
  EXPECT_EQ(saffmanMeiLiftForce(d, kRho, kMu, Vec3(V, 0, 0), Vec3::Zero()).norm(), 0.0);
}

TEST(BedLift, LinearShearEqualsWibergSmithTopMinusBottom) {
  // Wiberg & Smith (1985): F_L = ½ ρ C_L A (u_T² − u_B²) with u_T, u_B the relative velocities
  // at the stone's top and bottom. Shear u = (u0 + γ z, 0, 0), stone at rest at z = 0:
  // u_T = u0 + γ d/2, u_B = u0 − γ d/2 → F_L = ρ C_L A γ d u0 along +z (tolerance 1e-13).
  const double d = 0.109, cl = 0.2, u0 = 0.6, gamma = 12.0;
  Eigen::Matrix3d J = Eigen::Matrix3d::Zero();
  J(0, 2) = gamma;  // ∂u_x/∂z
  const Vec3 f = bedLiftForce(cl, d, kRho, Vec3(u0, 0, 0), J);
  const double area = 0.25 * std::numbers::pi * d * d;
  const double uT = u0 + 0.5 * gamma * d, uB = u0 - 0.5 * gamma * d;
  const double wibergSmith = 0.5 * kRho * cl * area * (uT * uT - uB * uB);
  EXPECT_NEAR(f.z(), wibergSmith, 1e-13 * wibergSmith);
  EXPECT_GT(f.z(), 0.0);  // towards the faster flow
  EXPECT_EQ(f.x(), 0.0);
  EXPECT_EQ(f.y(), 0.0);
  // A stone moving faster than the fluid at its centre (w < 0) is pushed towards the bed: the
  // slower side is then the one where |w| is larger.
  EXPECT_LT(bedLiftForce(cl, d, kRho, Vec3(-u0, 0, 0), J).z(), 0.0);
  // On a 1:1 slope the bed normal is n = (0, −1, 1)/√2: a shear along n lifts along n.
  const Vec3 n = Vec3(0, -1, 1).normalized();
  const Eigen::Matrix3d Jn = gamma * Vec3(1, 0, 0) * n.transpose();  // u = (u0 + γ n·x) e_x
  const Vec3 fn = bedLiftForce(cl, d, kRho, Vec3(u0, 0, 0), Jn);
  EXPECT_NEAR((fn - wibergSmith * n).norm(), 0.0, 1e-13 * wibergSmith);
  // The part of the gradient along w (a flow accelerating past the stone) gives no lift.
  Eigen::Matrix3d along = Eigen::Matrix3d::Zero();
  along(0, 0) = gamma;
  EXPECT_NEAR(bedLiftForce(cl, d, kRho, Vec3(u0, 0, 0), along).norm(), 0.0, 1e-15);
  // Uniform flow or no slip: no lift.
  EXPECT_EQ(bedLiftForce(cl, d, kRho, Vec3(u0, 0, 0), Eigen::Matrix3d::Zero()).norm(), 0.0);
  EXPECT_EQ(bedLiftForce(cl, d, kRho, Vec3::Zero(), J).norm(), 0.0);
  // Linear in C_L.
  EXPECT_NEAR(bedLiftForce(0.1, d, kRho, Vec3(u0, 0, 0), J).z(), 0.5 * f.z(), 1e-15 * f.z());
}

TEST(SaffmanMeiLift, MeiCorrectionByHand) {
  // Re_p = 10, Re_s = 5 → β = 0.25: C = (1 − 0.3314·0.5) e^(−1) + 0.3314·0.5 (tol 1e-14).
  EXPECT_NEAR(meiLiftCorrection(10.0, 5.0), (1 - 0.1657) * std::exp(-1.0) + 0.1657, 1e-14);
  // Re_p = 100, Re_s = 50 → β = 0.25: C = 0.0524 √25 = 0.262.
  EXPECT_NEAR(meiLiftCorrection(100.0, 50.0), 0.262, 1e-14);
  EXPECT_DOUBLE_EQ(meiLiftCorrection(0.0, 1.0), 1.0);
}

TEST(AddedMass, UniformlyAcceleratingSphereInQuiescentFluid) {
  // Exact: F = −C_m ρ V a with C_m = 1/2 (potential flow).
  const double v = sphereVolume(0.05), acc = 3.0;
  const Vec3 f = addedMassForce(0.5, v, kRho, Vec3::Zero(), Vec3(acc, 0, 0));
  EXPECT_DOUBLE_EQ(f.x(), -0.5 * kRho * v * acc);
}

TEST(BassetHistory, StepChangeDecaysAsInverseSqrtTime) {
  // w jumps from 0 to W over one interval h at t = 0: the exact Basset force for a step is
  // F = K W / √t; the piecewise-linear ramp gives K W · 2(√t − √(t − h))/h = K W/√t (1 + h/(4t) +
  // ...). At t ≥ 100 h the relative difference is below 0.3 %.
  const double d = 1e-3, W = 0.01, h = 1e-4;
  const double K = bassetCoefficient(d, kRho, kMu);
  EXPECT_NEAR(K, 1.5 * d * d * std::sqrt(kPi * kRho * kMu), 1e-18);
  std::vector<double> t{0.0};
  std::vector<Vec3> w{Vec3::Zero()};
  std::vector<double> force;
  for (int n = 1; n <= 1600; ++n) {
    t.push_back(n * h);
    w.push_back(Vec3(W, 0, 0));
    if (n == 100 || n == 400 || n == 1600) {
      const double F = bassetHistoryForce(d, kRho, kMu, t, w).x();
      EXPECT_NEAR(F, K * W / std::sqrt(t.back()), 3e-3 * K * W / std::sqrt(t.back()));
      force.push_back(F);
    }
  }
  // ∝ 1/√t: quadrupling t halves the force (to 0.2 %).
  EXPECT_NEAR(force[1] / force[0], 0.5, 1e-3);
  EXPECT_NEAR(force[2] / force[1], 0.5, 1e-3);
}

TEST(BassetHistory, LinearRampIsIntegratedExactly) {
  // w = α τ: ∫ α/√(t−τ) dτ from 0 to t = 2 α √t, exact for any (non-uniform) sampling.
  const double alpha = 2.0;
  std::vector<double> t{0.0, 0.1, 0.15, 0.4, 0.41, 1.0};
  std::vector<Vec3> w;
  for (double x : t) w.push_back(Vec3(0, alpha * x, 0));
  EXPECT_NEAR(bassetHistoryIntegral(t, w).y(), 2 * alpha * std::sqrt(1.0), 1e-14);
}

TEST(WallCorrection, FarFromTheWallTendsToOne) {
  // Far field: λ⊥ = 1 + 9/8 (a/h) + O((a/h)²) (Lorentz) and λ∥ = 1 + 9/16 (a/h) + O((a/h)²).
  for (double ratio : {100.0, 1000.0}) {
    EXPECT_NEAR(brennerNormalFactor(ratio), 1.0 + 9.0 / 8.0 / ratio, 2.0 / (ratio * ratio));
    EXPECT_NEAR(faxenParallelFactor(ratio), 1.0 + 9.0 / 16.0 / ratio, 1.0 / (ratio * ratio));
  }
  EXPECT_NEAR(brennerNormalFactor(1e6), 1.0, 2e-6);
  EXPECT_NEAR(faxenParallelFactor(1e6), 1.0, 1e-6);
}

TEST(WallCorrection, BrennerTableValues) {
  // Brenner (1961) Table 1 (α = arcosh(h/a) → λ): 1.0 → 3.036, 2.0 → 1.413, 3.0 → 1.125 (as
  // printed, 3 decimals: tolerance 6e-4 absolute); 0.5 → 9.252 (tolerance 1e-3).
  EXPECT_NEAR(brennerNormalFactor(std::cosh(0.5)), 9.252, 1e-3);
  EXPECT_NEAR(brennerNormalFactor(std::cosh(1.0)), 3.036, 6e-4);
  EXPECT_NEAR(brennerNormalFactor(std::cosh(2.0)), 1.413, 6e-4);
  EXPECT_NEAR(brennerNormalFactor(std::cosh(3.0)), 1.125, 6e-4);
  // Near contact: lubrication λ⊥ → a / (h − a) (leading order; within 20 % at gap 1e-2 a).
  const double gap = 1e-2;
  EXPECT_NEAR(brennerNormalFactor(1.0 + gap) * gap, 1.0, 0.2);
  // Faxén at h = 2a: 1 / (1 − 9/32 + 1/64 − 45/4096 − 1/512) (tol 1e-14 relative).
  EXPECT_NEAR(faxenParallelFactor(2.0), 1.0 / (1 - 9.0 / 32 + 1.0 / 64 - 45.0 / 4096 - 1.0 / 512),
              1e-14);
}

TEST(Turbulence, NormalGeneratorStatistics) {
  // 3 × 40000 draws: mean 0 ± 0.02, variance 1 ± 0.03 (≥ 4 standard errors), components
  // uncorrelated ± 0.03; deterministic in (seed, id, draw).
  const int n = 40000;
  Vec3 sum = Vec3::Zero(), sq = Vec3::Zero();
  double xy = 0;
  for (int i = 0; i < n; ++i) {
    const Vec3 z =
        standardNormal3(7, static_cast<std::uint64_t>(i % 97), static_cast<std::uint64_t>(i));
    sum += z;
    sq += z.cwiseProduct(z);
    xy += z.x() * z.y();
  }
  for (int c = 0; c < 3; ++c) {
    EXPECT_NEAR(sum[c] / n, 0.0, 0.02);
    EXPECT_NEAR(sq[c] / n, 1.0, 0.03);
  }
  EXPECT_NEAR(xy / n, 0.0, 0.03);
  EXPECT_EQ(standardNormal3(1, 2, 3), standardNormal3(1, 2, 3));
  EXPECT_NE(standardNormal3(1, 2, 3), standardNormal3(1, 2, 4));
  EXPECT_NEAR(turbulentVelocityScale(1.5), 1.0, 1e-15);
}

TEST(Turbulence, OrnsteinUhlenbeckKeepsUnitVarianceAndCorrelation) {
  // Stationary OU: variance stays 1; lag-one correlation exp(−Δt/T) (tol 0.02, 20000 paths).
  const int n = 20000;
  const double dt = 0.01, T = 0.05, a = std::exp(-dt / T);
  double var = 0, corr = 0;
  for (int i = 0; i < n; ++i) {
    const auto id = static_cast<std::uint64_t>(i);
    const Vec3 z0 = standardNormal3(3, id, 0);
    Vec3 z = z0;
    for (std::uint64_t s = 1; s <= 5; ++s)
      z = ornsteinUhlenbeckStep(z, dt, T, standardNormal3(3, id, s));
    var += z.squaredNorm() / 3;
    const Vec3 z1 = ornsteinUhlenbeckStep(z0, dt, T, standardNormal3(3, id, 99));
    corr += z0.dot(z1) / 3;
  }
  EXPECT_NEAR(var / n, 1.0, 0.02);
  EXPECT_NEAR(corr / n, a, 0.02);
}

TEST(Turbulence, LengthScaleOfKEpsilon) {
  // L = C_mu^{3/4} k^{3/2} / eps: k = 0.04 m²/s², eps = 0.01 m²/s³ → 0.09^0.75 · 0.008 / 0.01
  // = 0.13145 m (tol 1e-12 relative); no dissipation → unbounded; no k → 0.
  EXPECT_NEAR(turbulentLengthScale(0.04, 0.01), std::pow(0.09, 0.75) * 0.8, 1e-12);
  EXPECT_TRUE(std::isinf(turbulentLengthScale(0.04, 0.0)));
  EXPECT_EQ(turbulentLengthScale(0.0, 0.01), 0.0);
}

namespace {
// R(x) = ∫ χ² S df by an independent route: f = t / (1 − t) maps (0, 1) onto (0, ∞), Simpson's
// rule in t with 400 000 intervals (the integrand vanishes at both ends).
double admittanceByMappedQuadrature(double x) {
  const auto g = [x](double t) {
    if (t <= 0.0 || t >= 1.0) return 0.0;
    const double f = t / (1.0 - t), dfdt = 1.0 / ((1.0 - t) * (1.0 - t));
    const double chi = 1.0 / (1.0 + std::pow(2.0 * x * f, 4.0 / 3.0));
    return 4.0 / std::pow(1.0 + 70.8 * f * f, 5.0 / 6.0) * chi * chi * dfdt;
  };
  const int n = 400000;
  const double h = 1.0 / n;
  double sum = 0.0;
  for (int i = 1; i < n; ++i) sum += (i % 2 == 1 ? 4.0 : 2.0) * g(i * h);
  // ∫ S df in closed form: 4/√70.8 · B(1/2, 1/3)/2 (= 0.99986 with ESDU's rounded 70.8).
  return sum * h / 3.0 / (4.0 / std::sqrt(70.8) * 0.5 * std::beta(0.5, 1.0 / 3.0));
}
}  // namespace

TEST(Turbulence, AdmittanceVarianceFactorLimits) {
  // Small body: the whole von Kármán spectrum loads it, R → 1, less the inertial range beyond f =
  // 1/(2x), where S ∝ f^{-5/3}: 1 − R ∝ x^{2/3} (ratio over a decade 10^{2/3}, tol 2 %; R(1e-6)
  // within 1e-4 of 1). Large body: R → 2 · (3/4) B(3/4, 5/4) / x = 1.6661/x (∫ (1 + u^{4/3})^{-2}
  // du = (3/4) B(3/4, 5/4); tol 1e-3 relative at x = 1e4, 1e7).
  EXPECT_NEAR(admittanceVarianceFactor(1e-6), 1.0, 1e-4);
  EXPECT_EQ(admittanceVarianceFactor(0.0), 1.0);
  EXPECT_NEAR((1 - admittanceVarianceFactor(1e-3)) / (1 - admittanceVarianceFactor(1e-4)) /
                  std::pow(10.0, 2.0 / 3.0),
              1.0, 0.02);
  const double c = 1.5 * std::beta(0.75, 1.25);
  EXPECT_NEAR(c, 1.66608, 1e-5);
  for (double x : {1e4, 1e7}) EXPECT_NEAR(admittanceVarianceFactor(x) * x / c, 1.0, 1e-3) << x;
  // Monotonic decrease over the table and beyond.
  double last = 1.0 + 1e-12;
  for (double lx = -5.0; lx <= 6.0; lx += 0.01) {
    const double r = admittanceVarianceFactor(std::pow(10.0, lx));
    EXPECT_LT(r, last) << lx;
    last = r;
  }
}

TEST(Turbulence, AdmittanceVarianceFactorMatchesAnIndependentQuadrature) {
  // Table (log–log interpolation) against the mapped quadrature, tol 2e-4 relative, at stone
  // sizes from a tenth of the eddy size (above a bed) to 25 eddy sizes (pore-scale turbulence).
  for (double x : {0.1, 0.3, 1.0, 2.0, 5.0, 25.0}) {
    const double ref = admittanceByMappedQuadrature(x);
    EXPECT_NEAR(admittanceVarianceFactor(x) / ref, 1.0, 2e-4) << x << ": reference " << ref;
  }
}

TEST(RotationalDrag, StokesTorque) {
  // T = −8 π μ a³ Ω in a fluid at rest (Happel & Brenner), a = d/2.
  const double d = 2e-3, omega = 5.0;
  const Vec3 t = rotationalDragTorque(d, kMu, Vec3(0, 0, omega), Vec3::Zero());
  EXPECT_NEAR(t.z(), -8 * kPi * kMu * std::pow(d / 2, 3) * omega, 1e-20);
  // Co-rotating with the fluid (Ω = ω/2): no torque.
  EXPECT_NEAR(rotationalDragTorque(d, kMu, Vec3(0, 0, 1), Vec3(0, 0, 2)).norm(), 0.0, 1e-20);
}
