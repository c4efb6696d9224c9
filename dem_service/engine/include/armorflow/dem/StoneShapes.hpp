#pragma once
// Armour-stone shape categories and the CP90/250 mass grading.
//
// Shape categories (Zingg 1935, Schweiz. Mineral. Petrogr. Mitt. 15:39; used for armour stones in
// the seed paper §3.3 after its ref. [10]) by the axis ratios of a stone with long, intermediate
// and short axes L ≥ I ≥ S: compact I/L > 2/3 and S/I > 2/3; platy (disc) I/L > 2/3, S/I < 2/3;
// elongated (rod) I/L < 2/3, S/I > 2/3. The nominal ratios below lie inside each class.
//
// Grading CP90/250 (EN 13383-1 coarse grading; sieve sizes 90–250 mm). The seed paper gives the
// mass statistics of the flume stones: mean 2.69 kg, σ 1.93 kg (and Dn50 = 0.109 m, σ 0.0279 m).
// The masses are drawn from a lognormal distribution truncated to the class limits, whose
// parameters (μ, s of ln m) are fitted so that the *truncated* distribution has the given mean and
// σ. The class limits are sieve sizes D; the nominal diameter is Dn = 0.84 D (CIRIA/CUR/CETMEF
// 2007, The Rock Manual, §3.4.2), so m ∈ [ρ (0.84 D_min)³, ρ (0.84 D_max)³].
#include <array>
#include <cstddef>
#include <string>
#include <string_view>

#include "armorflow/dem/RevetmentRandom.hpp"

namespace armorflow::dem {

enum class StoneShape : int { Platy = 0, Elongated = 1, Compact = 2 };

struct StoneShapeInfo {
  StoneShape shape;
  std::string_view name;
  double intermediateOverLong;  // I/L, nominal
  double shortOverLong;         // S/L, nominal
  std::string_view description;
};

// The checked-in table of categories, indexed by static_cast<int>(StoneShape).
const std::array<StoneShapeInfo, 3>& stoneShapes();
const StoneShapeInfo& stoneShapeInfo(StoneShape s);
// Throws armorflow::Error(Config) listing the valid names.
StoneShape stoneShapeFromName(std::string_view name);

struct StoneGrading {
  double meanMass = 2.69;         // kg, of the (truncated) distribution
  double sdMass = 1.93;           // kg
  double sieveMin = 0.090;        // m, class limits (sieve sizes)
  double sieveMax = 0.250;        // m
  double nominalPerSieve = 0.84;  // Dn / D
};

// Lognormal masses truncated to the class limits, fitted to mean and σ of the truncated
// distribution (Newton iteration on the closed-form truncated moments).
class StoneMassDistribution {
 public:
  // Throws armorflow::Error(Config) if the grading is inconsistent (e.g. mean outside the mass
  // limits or no lognormal fits).
  StoneMassDistribution(const StoneGrading& grading, double density);

  double sample(RevetmentRandom& rng) const;   // kg
  double massMin() const { return mMin_; }     // kg
  double massMax() const { return mMax_; }     // kg
  double mu() const { return mu_; }            // mean of ln(m / 1 kg) before truncation
  double sigma() const { return s_; }          // standard deviation of ln m before truncation
  double mean() const;                         // kg, of the truncated distribution
  double sd() const;                           // kg
  double density() const { return density_; }  // kg/m³
  // Nominal diameter (m / ρ)^(1/3), m.
  double nominalDiameter(double mass) const;

 private:
  double moment(int k) const;  // E[m^k] of the truncated distribution
  double mMin_, mMax_, mu_ = 0.0, s_ = 1.0, density_;
};

}  // namespace armorflow::dem
