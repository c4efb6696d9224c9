#pragma once
// Critical time step of the explicit integration, before the safety factor:
//
//   Δt_crit = min over bodies b of min( sqrt(m_b / k_n), sqrt(m_t,b / k_s) ),
//   m_t,b   = 1 / (1/m_b + d_b² / I_min,b)    (effective mass of a tangential contact at the
//                                              body's outermost point, d_b = max |arm| + r)
//
// with k_n, k_s the largest of the stone–stone and stone–wall stiffnesses. sqrt(m/k) is PFC's
// per-body estimate (PFC 6 manual, "Timestep determination", one contact per body); for a sphere
// the tangential mode (m_t = m/3.5) is the stiffer one. A contact between two equal bodies has
// ω = sqrt(2k/m), for which leapfrog is stable below Δt = 2/ω = 1.41 sqrt(m/k); the safety factor
// (default 0.2) leaves room for several contacts per body and damping.
#include "armorflow/dem/BallArrays.hpp"
#include "armorflow/dem/BodyArrays.hpp"
#include "armorflow/dem/ContactParams.hpp"

namespace armorflow::dem {

// +infinity for an empty scene.
double criticalTimeStep(const BodyArrays& bodies, const BallArrays& balls,
                        const ContactParams& stone, const ContactParams& wall);

}  // namespace armorflow::dem
