#include "armorflow/fluid/ForceLaws.hpp"

#include <algorithm>
#include <cassert>
#include <cmath>
#include <limits>
#include <numbers>
#include <vector>

#include <Eigen/Geometry>  // cross product

namespace armorflow::fluid {
namespace {
constexpr double kPi = std::numbers::pi;

std::uint64_t splitMix64(std::uint64_t x) {
  x += 0x9E3779B97F4A7C15ull;
  x = (x ^ (x >> 30)) * 0xBF58476D1CE4E5B9ull;
  x = (x ^ (x >> 27)) * 0x94D049BB133111EBull;
  return x ^ (x >> 31);
}
// Uniform in (0, 1]: 53 random bits, never 0 (so the log in Box–Muller is finite).
double uniformOpenZero(std::uint64_t bits) {
  return (static_cast<double>(bits >> 11) + 1.0) * (1.0 / 9007199254740992.0);
}
}  // namespace

Vec3 pressureGradientForce(double volume, const Vec3& dynamicPressureGradient) {
  return -volume * dynamicPressureGradient;
}

Vec3 buoyancyForce(double volume, double fluidDensity, const Vec3& gravity) {
  return -fluidDensity * volume * gravity;
}

double meiLiftCorrection(double Rep, double Res) {
  if (!(Rep > 0.0)) return 1.0;
  const double beta = 0.5 * Res / Rep;
  const double sb = std::sqrt(beta);
  if (Rep <= 40.0) return (1.0 - 0.3314 * sb) * std::exp(-0.1 * Rep) + 0.3314 * sb;
  return 0.0524 * std::sqrt(beta * Rep);
}

Vec3 saffmanMeiLiftForce(double diameter, double fluidDensity, double viscosity, const Vec3& relVel,
                         const Vec3& vorticity) {
  const double omega = vorticity.norm();
  const double w = relVel.norm();
  if (omega <= 0.0 || w <= 0.0) return Vec3::Zero();
  const double Rep = fluidDensity * diameter * w / viscosity;
  const double Res = fluidDensity * diameter * diameter * omega / viscosity;
  return 1.615 * diameter * diameter * std::sqrt(fluidDensity * viscosity / omega) *
         meiLiftCorrection(Rep, Res) * relVel.cross(vorticity);
}

Vec3 bedLiftForce(double coefficient, double diameter, double fluidDensity, const Vec3& relVel,
                  const Eigen::Matrix3d& velocityGradient) {
  const double w2 = relVel.squaredNorm();
  if (!(w2 > 0.0)) return Vec3::Zero();
  const Vec3 g = velocityGradient.transpose() * relVel;  // ½ ∇|w|² (v uniform over the stone)
  const Vec3 across = g - (g.dot(relVel) / w2) * relVel;
  const double area = 0.25 * kPi * diameter * diameter;
  return coefficient * fluidDensity * area * diameter * across;
}

Vec3 addedMassForce(double coefficient, double volume, double fluidDensity,
                    const Vec3& fluidAcceleration, const Vec3& particleAcceleration) {
  return coefficient * fluidDensity * volume * (fluidAcceleration - particleAcceleration);
}

double bassetCoefficient(double diameter, double fluidDensity, double viscosity) {
  return 1.5 * diameter * diameter * std::sqrt(kPi * fluidDensity * viscosity);
}

Vec3 bassetHistoryIntegral(std::span<const double> times, std::span<const Vec3> relVel) {
  assert(times.size() == relVel.size());
  Vec3 sum = Vec3::Zero();
  if (times.size() < 2) return sum;
  const double t = times.back();
  for (std::size_t j = 0; j + 1 < times.size(); ++j) {
    const double h = times[j + 1] - times[j];
    assert(h > 0.0);
    const double kernel = 2.0 * (std::sqrt(t - times[j]) - std::sqrt(t - times[j + 1]));
    sum += (relVel[j + 1] - relVel[j]) * (kernel / h);
  }
  return sum;
}

Vec3 bassetHistoryForce(double diameter, double fluidDensity, double viscosity,
                        std::span<const double> times, std::span<const Vec3> relVel) {
  return bassetCoefficient(diameter, fluidDensity, viscosity) *
         bassetHistoryIntegral(times, relVel);
}

double faxenParallelFactor(double distanceOverRadius) {
  const double r = 1.0 / distanceOverRadius;  // a / h
  const double r3 = r * r * r;
  return 1.0 / (1.0 - 9.0 / 16.0 * r + 0.125 * r3 - 45.0 / 256.0 * r3 * r - 0.0625 * r3 * r * r);
}

double brennerNormalFactor(double distanceOverRadius) {
  const double alpha = std::acosh(distanceOverRadius);
  const double sa = std::sinh(alpha), s2a = std::sinh(2.0 * alpha);
  double sum = 0.0;
  // The terms fall off like exp(−(2n+1)α) once (n+½)α ≳ 1; near contact (small α) that takes
  // O(1/α) terms. Each bracket is evaluated scaled by exp(−(2n+1)α) to avoid overflow.
  for (int n = 1; n < 100000; ++n) {
    const double m = 2.0 * n + 1.0;
    const double x = m * alpha;  // = 2 (n + ½) α
    const double ex = std::exp(-x), e2x = ex * ex;
    const double num = (1.0 - e2x) + m * s2a * ex;  // (2 sinh x + m sinh 2α)/e^x
    const double den =
        (1.0 - 2.0 * ex + e2x) - m * m * sa * sa * ex;  // (4 sinh²(x/2) − m² sinh²α)/e^x
    const double term = n * (n + 1.0) / ((2.0 * n - 1.0) * (2.0 * n + 3.0)) * (num / den - 1.0);
    sum += term;
    if (std::abs(term) < 1e-15 * std::abs(sum)) break;
  }
  return 4.0 / 3.0 * sa * sum;
}

double turbulentVelocityScale(double k) { return std::sqrt(2.0 / 3.0 * std::max(k, 0.0)); }

double turbulentLengthScale(double k, double epsilon, double cmu) {
  if (!(k > 0.0)) return 0.0;
  if (!(epsilon > 0.0)) return std::numeric_limits<double>::infinity();
  return std::pow(cmu, 0.75) * std::pow(k, 1.5) / epsilon;
}

namespace {
// R(x) by Simpson's rule in ln f on [1e-9 / max(1, x), 1e9]: the truncated tails are < 2e-7.
double admittanceQuadrature(double x) {
  const auto integrand = [x](double lnf) {
    const double f = std::exp(lnf);
    const double spectrum = 4.0 / std::pow(1.0 + 70.8 * f * f, 5.0 / 6.0);
    const double chi = 1.0 / (1.0 + std::pow(2.0 * x * f, 4.0 / 3.0));
    return f * spectrum * chi * chi;  // d f = f d ln f
  };
  // Both factors have their knees near f = 1/8.4 and f = 1/(2x); the interval covers both by
  // many decades on either side.
  const double lo = std::log(1e-9 / std::max(1.0, x)), hi = std::log(1e9);
  const int n = 3000;  // even; h ≈ 0.018 in ln f
  const double h = (hi - lo) / n;
  double sum = integrand(lo) + integrand(hi);
  for (int i = 1; i < n; ++i) sum += (i % 2 == 1 ? 4.0 : 2.0) * integrand(lo + i * h);
  // ESDU's rounded 70.8 leaves ∫ S df = 4/√70.8 · B(1/2, 1/3)/2 = 0.99986: R is the fraction of
  // that, so R(0) = 1 exactly.
  const double spectrumIntegral = 4.0 / std::sqrt(70.8) * 0.5 * std::beta(0.5, 1.0 / 3.0);
  return sum * h / 3.0 / spectrumIntegral;
}

struct AdmittanceTable {
  static constexpr double lnLo = -9.210340371976182;  // ln 1e-4
  static constexpr double lnHi = 11.512925464970229;  // ln 1e5
  static constexpr int nodes = 541;                   // 26 per decade
  std::vector<double> lnR;
  AdmittanceTable() : lnR(nodes) {
    for (int i = 0; i < nodes; ++i)
      lnR[static_cast<std::size_t>(i)] =
          std::log(admittanceQuadrature(std::exp(lnLo + (lnHi - lnLo) * i / (nodes - 1))));
  }
};
}  // namespace

double admittanceVarianceFactor(double x) {
  if (!(x > 0.0)) return 1.0;
  static const AdmittanceTable table;  // thread-safe one-time initialisation
  const double lnx = std::log(x);
  const auto& t = table.lnR;
  if (lnx <= AdmittanceTable::lnLo)  // 1 − R ~ c x^{2/3} (the inertial range's share) below it
    return 1.0 - (1.0 - std::exp(t.front())) * std::exp(2.0 / 3.0 * (lnx - AdmittanceTable::lnLo));
  if (lnx >= AdmittanceTable::lnHi)  // R ~ c / x beyond the table
    return std::exp(t.back() - (lnx - AdmittanceTable::lnHi));
  const double u = (lnx - AdmittanceTable::lnLo) / (AdmittanceTable::lnHi - AdmittanceTable::lnLo) *
                   (AdmittanceTable::nodes - 1);
  const auto i = std::min(static_cast<std::size_t>(u), t.size() - 2);
  const double w = u - static_cast<double>(i);
  return std::exp((1.0 - w) * t[i] + w * t[i + 1]);
}

double sphereFrontalSize(double diameter) { return std::sqrt(kPi / 4.0) * diameter; }

Vec3 standardNormal3(std::uint64_t seed, std::uint64_t id, std::uint64_t draw) {
  const std::uint64_t base = splitMix64(splitMix64(splitMix64(seed) ^ id) ^ draw);
  double u[4];
  for (int i = 0; i < 4; ++i)
    u[i] = uniformOpenZero(splitMix64(base + static_cast<std::uint64_t>(i)));
  const double r0 = std::sqrt(-2.0 * std::log(u[0])), r1 = std::sqrt(-2.0 * std::log(u[2]));
  return {r0 * std::cos(2.0 * kPi * u[1]), r0 * std::sin(2.0 * kPi * u[1]),
          r1 * std::cos(2.0 * kPi * u[3])};
}

Vec3 ornsteinUhlenbeckStep(const Vec3& z, double dt, double correlationTime, const Vec3& xi) {
  const double a = std::exp(-dt / correlationTime);
  return a * z + std::sqrt(std::max(0.0, 1.0 - a * a)) * xi;
}

Vec3 rotationalDragTorque(double diameter, double viscosity, const Vec3& particleAngularVelocity,
                          const Vec3& vorticity) {
  return kPi * viscosity * diameter * diameter * diameter *
         (0.5 * vorticity - particleAngularVelocity);
}

}  // namespace armorflow::fluid
