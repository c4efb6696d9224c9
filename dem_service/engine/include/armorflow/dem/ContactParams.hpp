#pragma once
// Parameters of PFC's linear contact model (Itasca PFC 6.0 manual, "Linear Model") and of its
// linear rolling-resistance extension ("Rolling Resistance Linear Model", rrlinear). One set for
// stone–stone contacts and one for stone–wall contacts.
namespace armorflow::dem {

struct ContactParams {
  double kn = 1.0e4;    // N/m, normal stiffness
  double ks = 1.0e4;    // N/m, shear stiffness
  double mu = 0.5;      // -, Coulomb friction coefficient
  double betaN = 0.4;   // -, normal critical damping ratio: c_n = 2 β_n sqrt(m_eff k_n)
  double betaS = 0.4;   // -, shear critical damping ratio:  c_s = 2 β_s sqrt(m_eff k_s)
  double muRoll = 0.0;  // -, rolling-resistance coefficient μ_r (used when rolling is on)
};

}  // namespace armorflow::dem
