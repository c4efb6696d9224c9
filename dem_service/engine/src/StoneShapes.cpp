#include "armorflow/dem/StoneShapes.hpp"

#include <cmath>

#include "armorflow/common/Error.hpp"
#include "armorflow/common/Log.hpp"

namespace armorflow::dem {
namespace {

constexpr std::array<StoneShapeInfo, 3> kShapes{{
    {StoneShape::Platy, "platy", 0.90, 0.45,
     "disc-like: I/L > 2/3, S/I < 2/3 (nominal 1 : 0.90 : 0.45)"},
    {StoneShape::Elongated, "elongated", 0.55, 0.45,
     "rod-like: I/L < 2/3, S/I > 2/3 (nominal 1 : 0.55 : 0.45)"},
    {StoneShape::Compact, "compact", 0.85, 0.72,
     "equant: I/L > 2/3, S/I > 2/3 (nominal 1 : 0.85 : 0.72)"},
}};

double Phi(double x) { return 0.5 * std::erfc(-x / std::sqrt(2.0)); }

// E[m^k] of a lognormal (mu, s) truncated to [a, b].
double truncatedMoment(double mu, double s, double la, double lb, int k) {
  const double z = Phi((lb - mu) / s) - Phi((la - mu) / s);
  const double ks2 = k * s * s;
  return std::exp(k * mu + 0.5 * k * ks2) * (Phi((lb - mu - ks2) / s) - Phi((la - mu - ks2) / s)) /
         z;
}

}  // namespace

const std::array<StoneShapeInfo, 3>& stoneShapes() { return kShapes; }

const StoneShapeInfo& stoneShapeInfo(StoneShape s) {
  return kShapes[static_cast<std::size_t>(static_cast<int>(s))];
}

StoneShape stoneShapeFromName(std::string_view name) {
  for (const auto& s : kShapes)
    if (s.name == name) return s.shape;
  throw configError("stone shape '" + std::string(name) +
                    "' is unknown; valid shapes: platy, elongated, compact");
}

StoneMassDistribution::StoneMassDistribution(const StoneGrading& g, double density)
    : density_(density) {
  if (!(density > 0.0) || !(g.sieveMin > 0.0) || !(g.sieveMax > g.sieveMin) ||
      !(g.nominalPerSieve > 0.0) || !(g.meanMass > 0.0) || !(g.sdMass > 0.0))
    throw configError(fmt() << "stone grading: density " << density << " kg/m3, sieve sizes ["
                            << g.sieveMin << ", " << g.sieveMax << "] m, mean " << g.meanMass
                            << " kg, sd " << g.sdMass
                            << " kg: expected positive values and sieveMax > sieveMin");
  const double dMin = g.nominalPerSieve * g.sieveMin, dMax = g.nominalPerSieve * g.sieveMax;
  mMin_ = density * dMin * dMin * dMin;
  mMax_ = density * dMax * dMax * dMax;
  if (!(g.meanMass > mMin_ && g.meanMass < mMax_))
    throw configError(fmt() << "stone grading: mean mass " << g.meanMass
                            << " kg lies outside the class limits [" << mMin_ << ", " << mMax_
                            << "] kg (density " << density << " kg/m3)");
  // Start from the untruncated fit, then Newton on (mean, sd) of the truncated distribution.
  s_ = std::sqrt(std::log(1.0 + (g.sdMass / g.meanMass) * (g.sdMass / g.meanMass)));
  mu_ = std::log(g.meanMass) - 0.5 * s_ * s_;
  const double la = std::log(mMin_), lb = std::log(mMax_);
  const auto residual = [&](double mu, double s, double& f0, double& f1) {
    const double m1 = truncatedMoment(mu, s, la, lb, 1), m2 = truncatedMoment(mu, s, la, lb, 2);
    f0 = m1 - g.meanMass;
    f1 = std::sqrt(std::max(0.0, m2 - m1 * m1)) - g.sdMass;
  };
  bool converged = false;
  for (int it = 0; it < 100 && !converged; ++it) {
    double f0, f1, a0, a1, b0, b1;
    residual(mu_, s_, f0, f1);
    if (std::abs(f0) < 1e-12 * g.meanMass && std::abs(f1) < 1e-12 * g.sdMass) {
      converged = true;
      break;
    }
    const double h = 1e-7;
    residual(mu_ + h, s_, a0, a1);
    residual(mu_, s_ + h, b0, b1);
    const double j00 = (a0 - f0) / h, j01 = (b0 - f0) / h, j10 = (a1 - f1) / h, j11 = (b1 - f1) / h;
    const double det = j00 * j11 - j01 * j10;
    if (!std::isfinite(det) || det == 0.0) break;
    double dmu = (j11 * f0 - j01 * f1) / det, ds = (-j10 * f0 + j00 * f1) / det;
    // Damped step: keep s positive and the step moderate.
    const double scale = std::min(1.0, 0.5 / std::max(std::abs(dmu), std::abs(ds)));
    mu_ -= scale * dmu;
    s_ = std::max(0.02, s_ - scale * ds);
  }
  if (!converged)
    throw configError(fmt() << "stone grading: no lognormal truncated to [" << mMin_ << ", "
                            << mMax_ << "] kg has mean " << g.meanMass << " kg and sd " << g.sdMass
                            << " kg");
}

double StoneMassDistribution::moment(int k) const {
  return truncatedMoment(mu_, s_, std::log(mMin_), std::log(mMax_), k);
}
double StoneMassDistribution::mean() const { return moment(1); }
double StoneMassDistribution::sd() const {
  const double m1 = moment(1);
  return std::sqrt(std::max(0.0, moment(2) - m1 * m1));
}

double StoneMassDistribution::sample(RevetmentRandom& rng) const {
  // Rejection from the untruncated lognormal (acceptance = kept fraction, ≈ 0.5–0.75 here).
  for (;;) {
    const double m = std::exp(mu_ + s_ * rng.normal());
    if (m >= mMin_ && m <= mMax_) return m;
  }
}

double StoneMassDistribution::nominalDiameter(double mass) const {
  return std::cbrt(mass / density_);
}

}  // namespace armorflow::dem
