#include "armorflow/dem/PorosityGeometry.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>

namespace armorflow::dem {
namespace {

constexpr double kPi = std::numbers::pi;

double safeSqrt(double x) { return std::sqrt(std::max(0.0, x)); }

// The primitives below take w = sqrt(1 − a² − z²) as an argument, because at the upper limit of the
// corner integral it is known exactly (it equals the other bound) while computing it from z would
// cancel catastrophically; asin(x/s) is written as atan2 for the same reason (asin is
// ill-conditioned near ±1).

// ∫ sqrt(s² − z²) dz = (z sqrt(s² − z²) + s² asin(z/s)) / 2, with s² = 1 − a², w = sqrt(s² − z²).
double chordPrimitive(double a, double z, double w) {
  return 0.5 * (z * w + (1.0 - a * a) * std::atan2(z, w));
}

// ∫ (1 − z²) asin(a / sqrt(1 − z²)) dz, 0 ≤ a < 1, z² ≤ 1 − a², w = sqrt(1 − a² − z²).
// Integrated by parts; see docs/porosity.md for the derivation.
double asinPrimitive(double a, double z, double w) {
  if (a == 0.0) return 0.0;
  const double s2 = 1.0 - a * a;
  const double u = std::atan2(a, w);   // asin(a / sqrt(1 − z²))
  const double as = std::atan2(z, w);  // asin(z / sqrt(1 − a²))
  const double bracket = 0.5 * (s2 * as - z * w) - 2.0 * as;
  return (z - z * z * z / 3.0) * u - (a / 3.0) * bracket - (2.0 / 3.0) * std::atan2(a * z, w);
}

// Primitive in z of the area of {x ≥ a, y ≥ b} within the disc of radius sqrt(1 − z²);
// wa = sqrt(1 − a² − z²), wb = sqrt(1 − b² − z²).
double cornerPrimitive(double a, double b, double z, double wa, double wb) {
  const double p = z - z * z * z / 3.0;
  const double t1 = 0.5 * (0.5 * kPi * p - asinPrimitive(a, z, wa) - asinPrimitive(b, z, wb));
  const double t2 = b > 0.0 ? -0.5 * b * chordPrimitive(b, z, wb) : 0.0;
  const double t3 = a > 0.0 ? -0.5 * a * chordPrimitive(a, z, wa) : 0.0;
  return t1 + t2 + t3 + a * b * z;
}

}  // namespace

double unitBallCornerVolume(double a, double b, double c) {
  if (a * a + b * b + c * c >= 1.0) return 0.0;
  if (a == 0.0 && b == 0.0) {  // a quarter of the cap above c
    return 0.25 * kPi * (1.0 - c) * (1.0 - c) * (2.0 + c) / 3.0;
  }
  const double zm = std::sqrt(1.0 - a * a - b * b);
  const double upper = cornerPrimitive(a, b, zm, b, a);
  const double lower =
      cornerPrimitive(a, b, c, safeSqrt(1.0 - a * a - c * c), safeSqrt(1.0 - b * b - c * c));
  return std::max(0.0, upper - lower);
}

double unitBallUpperOrthantVolume(double a, double b, double c) {
  constexpr double kInf = std::numeric_limits<double>::infinity();
  double v[3] = {a, b, c};
  for (int d = 0; d < 3; ++d) {
    if (v[d] >= 1.0) return 0.0;
    if (v[d] <= -1.0) v[d] = -kInf;
  }
  // Reflection: vol{x ≥ a} = vol{no bound in x} − vol{x ≥ −a}, for −1 < a < 0.
  for (int d = 0; d < 3; ++d) {
    if (v[d] < 0.0 && v[d] > -kInf) {
      double free[3] = {v[0], v[1], v[2]};
      double refl[3] = {v[0], v[1], v[2]};
      free[d] = -kInf;
      refl[d] = -v[d];
      return unitBallUpperOrthantVolume(free[0], free[1], free[2]) -
             unitBallUpperOrthantVolume(refl[0], refl[1], refl[2]);
    }
  }
  // Every bound is now ≥ 0 or absent; an absent bound doubles the corner at 0 (symmetry).
  double factor = 1.0;
  for (double& x : v) {
    if (x == -kInf) {
      x = 0.0;
      factor *= 2.0;
    }
  }
  return factor * unitBallCornerVolume(v[0], v[1], v[2]);
}

double sphereBoxVolume(const Eigen::Vector3d& centre, double radius, const Eigen::Vector3d& lo,
                       const Eigen::Vector3d& hi) {
  if (radius <= 0.0) return 0.0;
  for (int d = 0; d < 3; ++d) {
    if (hi[d] <= lo[d] || lo[d] >= centre[d] + radius || hi[d] <= centre[d] - radius) return 0.0;
  }
  double sum = 0.0;
  for (int corner = 0; corner < 8; ++corner) {
    double t[3];
    int sign = 1;
    for (int d = 0; d < 3; ++d) {
      const bool upper = (corner >> d) & 1;
      t[d] = ((upper ? hi[d] : lo[d]) - centre[d]) / radius;
      if (upper) sign = -sign;
    }
    sum += sign * unitBallUpperOrthantVolume(t[0], t[1], t[2]);
  }
  return std::max(0.0, sum) * radius * radius * radius;
}

double sphereCapVolume(double radius, double distance) {
  const double h = std::clamp(radius - distance, 0.0, 2.0 * radius);
  return kPi * h * h * (3.0 * radius - h) / 3.0;
}

double sphereSphereOverlapVolume(double r1, double r2, double d) {
  if (d >= r1 + r2) return 0.0;
  if (d <= std::abs(r1 - r2)) {
    const double r = std::min(r1, r2);
    return 4.0 / 3.0 * kPi * r * r * r;
  }
  const double g = r1 + r2 - d;
  return kPi * g * g *
         (d * d + 2.0 * d * r2 - 3.0 * r2 * r2 + 2.0 * d * r1 + 6.0 * r1 * r2 - 3.0 * r1 * r1) /
         (12.0 * d);
}

}  // namespace armorflow::dem

namespace armorflow::dem {

void chordOverlapPieces(double y, double z, double a, double e,
                        const std::vector<std::size_t>& others,
                        std::span<const Eigen::Vector3d> centres, std::span<const double> radii,
                        std::vector<std::pair<double, double>>& pieces) {
  for (std::size_t o : others) {
    const Eigen::Vector3d& co = centres[o];
    const double ro = radii[o];
    const double od2 = (y - co.y()) * (y - co.y()) + (z - co.z()) * (z - co.z());
    if (od2 >= ro * ro) continue;
    const double oh = std::sqrt(ro * ro - od2);
    const double p = std::max(a, co.x() - oh), q = std::min(e, co.x() + oh);
    if (q > p) pieces.emplace_back(p, q);
  }
}

}  // namespace armorflow::dem
