#pragma once
// PFC's linear contact model (Itasca PFC 6.0 manual, "Linear Model"; Cundall & Strack 1979):
// normal spring k_n and dashpot c_n = 2 β_n sqrt(m_eff k_n), incremental shear spring k_s with
// Coulomb limit μ F_n^l and shear dashpot c_s = 2 β_s sqrt(m_eff k_s) (off while sliding), optional
// linear rolling resistance (PFC "rrlinear": k_r = k_s R̄², |M_r| ≤ μ_r R̄ F_n^l). The contact point
// is the middle of the overlap. `allowTension = false` clamps the total normal force at zero (PFC
// dashpot mode 1, LIGGGHTS limitForce).
#include <string_view>

#include "armorflow/dem/ContactModel.hpp"

namespace armorflow::dem {

class LinearContactModel final : public ContactModel {
 public:
  LinearContactModel(const ContactParams& stone, const ContactParams& wall, bool rolling,
                     bool allowTension);
  std::string_view name() const override { return allowTension_ ? "linear" : "linear_no_tension"; }
  OverlapReport computeForces(BallArrays& balls, const WallSet& walls, VerletList& list, double dt,
                              int threads) override;

 private:
  template <bool kTension, bool kRolling>
  OverlapReport compute(BallArrays& balls, const WallSet& walls, VerletList& list, double dt,
                        int threads) const;
  bool allowTension_;
};

}  // namespace armorflow::dem
