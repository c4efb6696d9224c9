#include "armorflow/dem/LinearContactModel.hpp"

#include <omp.h>

#include <algorithm>
#include <cmath>
#include <vector>

#include "armorflow/dem/ContactLaws.hpp"
#include "armorflow/dem/Parallel.hpp"

namespace armorflow::dem {
namespace {

// A parameter set with the square roots hoisted: c = (2 β sqrt(k)) sqrt(m_eff).
struct Coefficients {
  double kn, ks, mu, muRoll, cnPerSqrtMass, csPerSqrtMass;
  explicit Coefficients(const ContactParams& p)
      : kn(p.kn),
        ks(p.ks),
        mu(p.mu),
        muRoll(p.muRoll),
        cnPerSqrtMass(2.0 * p.betaN * std::sqrt(p.kn)),
        csPerSqrtMass(2.0 * p.betaS * std::sqrt(p.ks)) {}
};

struct PairResult {
  Vec3 force;        // on ball i, N
  Vec3 nCrossShear;  // n × F_shear (torques are −arm · this)
  Vec3 moment;       // rolling moment on i, N·m
};

// One contact of ball i with a partner: normal n (towards i), overlap δ, relative velocity of i
// at the contact point, relative angular velocity, effective mass and radius. Updates the history
// in place. This only gathers the inputs of the plain laws in ContactLaws.hpp.
template <bool kTension, bool kRolling>
inline PairResult pairForce(const Coefficients& c, const Vec3& n, double overlap, const Vec3& vrel,
                            const Vec3& omegaRel, double meff, double rbar, double dt, Vec3& shear,
                            Vec3& roll) {
  const double vn = vrel.dot(n);
  const double sqrtM = std::sqrt(meff);
  const double fnSpring = c.kn * overlap;
  double fn = law::linearNormalForce(overlap, -vn, c.kn, c.cnPerSqrtMass * sqrtM);
  if constexpr (!kTension) fn = std::max(0.0, fn);
  const Vec3 vt = vrel - vn * n;
  const law::ShearForce s = law::linearShearForce(law::rotateIntoPlane(shear, n), vt, dt, c.ks,
                                                  c.csPerSqrtMass * sqrtM, c.mu, fnSpring);
  shear = s.spring;
  PairResult r{fn * n + s.total, n.cross(s.total), Vec3::Zero()};
  if constexpr (kRolling) {
    const Vec3 bend = omegaRel - omegaRel.dot(n) * n;
    r.moment =
        law::rollingResistanceMoment(law::rotateIntoPlane(roll, n), bend, dt,
                                     law::rollingStiffness(c.ks, rbar), c.muRoll * rbar * fnSpring);
    roll = r.moment;
  }
  return r;
}

inline void noteOverlap(OverlapReport& w, double ratio, std::uint32_t i, std::uint32_t partner,
                        bool wall) {
  if (ratio > w.ratio) {
    w.ratio = ratio;
    w.ball = i;
    w.partner = partner;
    w.wall = wall;
  }
}

}  // namespace

LinearContactModel::LinearContactModel(const ContactParams& stone, const ContactParams& wall,
                                       bool rolling, bool allowTension)
    : ContactModel(stone, wall, rolling), allowTension_(allowTension) {}

OverlapReport LinearContactModel::computeForces(BallArrays& balls, const WallSet& walls,
                                                VerletList& list, double dt, int threads) {
  if (allowTension_)
    return rolling_ ? compute<true, true>(balls, walls, list, dt, threads)
                    : compute<true, false>(balls, walls, list, dt, threads);
  return rolling_ ? compute<false, true>(balls, walls, list, dt, threads)
                  : compute<false, false>(balls, walls, list, dt, threads);
}

template <bool kTension, bool kRolling>
OverlapReport LinearContactModel::compute(BallArrays& balls, const WallSet& walls, VerletList& list,
                                          double dt, int threads) const {
  const std::size_t n = balls.size();
  const Coefficients cs(stone_), cw(wall_);
  const Vec3* __restrict x = balls.position.data();
  const double* __restrict rad = balls.radius.data();
  const Vec3* __restrict v = balls.velocity.data();
  const Vec3* __restrict w = balls.angularVelocity.data();
  const double* __restrict mass = balls.mass.data();
  Vec3* __restrict force = balls.force.data();
  Vec3* __restrict torque = balls.torque.data();
  const std::uint32_t* __restrict begin = list.pairBegin.data();
  const std::uint32_t* __restrict pj = list.pairJ.data();
  Vec3* __restrict shear = list.pairShear.data();
  Vec3* __restrict roll = list.pairRoll.data();
  std::uint8_t* __restrict touching = list.pairTouching.data();
  const std::uint32_t* __restrict wbegin = list.wallBegin.data();
  const std::uint32_t* __restrict wid = list.wallId.data();
  Vec3* __restrict wshear = list.wallShear.data();
  Vec3* __restrict wroll = list.wallRoll.data();
  const std::uint32_t* __restrict blockEnd = list.blockEnd.data();
  const std::size_t* __restrict blockOffset = list.blockOffset.data();
  Vec3* __restrict bufF = list.blockForce.data();
  Vec3* __restrict bufT = list.blockTorque.data();
  const std::size_t nBlocks = list.blockEnd.size();
  constexpr std::size_t kRows = VerletList::kBlockRows;

  const int nt = std::max(1, threads);
  std::vector<OverlapReport> reports(static_cast<std::size_t>(nt));
#pragma omp parallel num_threads(nt) if (n >= kMinParallelItems)
  {
    OverlapReport local;
#pragma omp for schedule(static)
    for (std::size_t blk = 0; blk < nBlocks; ++blk) {
      const std::size_t i0 = blk * kRows, i1 = std::min(n, i0 + kRows);
      // Partner shares of this block's rows; index j − i0.
      Vec3* __restrict jF = bufF + blockOffset[blk] - i0;
      Vec3* __restrict jT = bufT + blockOffset[blk] - i0;
      std::fill(bufF + blockOffset[blk], bufF + blockOffset[blk + 1], Vec3::Zero());
      std::fill(bufT + blockOffset[blk], bufT + blockOffset[blk + 1], Vec3::Zero());
      for (std::size_t i = i0; i < i1; ++i) {
        const Vec3 xi = x[i];
        const double ri = rad[i];
        const Vec3 vi = v[i];
        const Vec3 wi = w[i];
        const double mi = mass[i];
        Vec3 fi = Vec3::Zero();
        Vec3 ti = Vec3::Zero();
        for (std::uint32_t p = begin[i]; p < begin[i + 1]; ++p) {
          const std::uint32_t j = pj[p];
          const Vec3 d = xi - x[j];
          const double rj = rad[j];
          const double rsum = ri + rj;
          const double dist2 = d.squaredNorm();
          if (dist2 >= rsum * rsum) {  // apart: the history of a separated pair is zero
            if (touching[p]) {
              shear[p].setZero();
              roll[p].setZero();
              touching[p] = 0;
            }
            continue;
          }
          touching[p] = 1;
          const double dist = std::sqrt(dist2);
          const Vec3 nrm = d / dist;
          const double overlap = rsum - dist;
          const double ai = ri - 0.5 * overlap;  // centre → contact point distances
          const double aj = rj - 0.5 * overlap;
          const Vec3 vrel = vi - v[j] - (ai * wi + aj * w[j]).cross(nrm);
          const double mj = mass[j];
          const PairResult r =
              pairForce<kTension, kRolling>(cs, nrm, overlap, vrel, wi - w[j], mi * mj / (mi + mj),
                                            ri * rj / rsum, dt, shear[p], roll[p]);
          fi += r.force;
          ti -= ai * r.nCrossShear;
          jF[j] -= r.force;
          jT[j] -= aj * r.nCrossShear;
          if constexpr (kRolling) {
            ti += r.moment;
            jT[j] -= r.moment;
          }
          ++local.contacts;
          noteOverlap(local, overlap / std::min(ri, rj), static_cast<std::uint32_t>(i), j, false);
        }
        for (std::uint32_t k = wbegin[i]; k < wbegin[i + 1]; ++k) {
          const WallProximity prox = walls.proximity(wid[k], xi);
          if (prox.distance >= ri) {
            wshear[k].setZero();
            if constexpr (kRolling) wroll[k].setZero();
            continue;
          }
          const double overlap = ri - prox.distance;
          const double ai = ri - 0.5 * overlap;
          const Vec3 vrel = vi - ai * wi.cross(prox.normal);
          const PairResult r = pairForce<kTension, kRolling>(cw, prox.normal, overlap, vrel, wi, mi,
                                                             ri, dt, wshear[k], wroll[k]);
          fi += r.force;
          ti -= ai * r.nCrossShear;
          if constexpr (kRolling) ti += r.moment;
          ++local.wallContacts;
          noteOverlap(local, overlap / ri, static_cast<std::uint32_t>(i), wid[k], true);
        }
        force[i] = fi;
        torque[i] = ti;
      }
    }
    // Each ball adds the shares left in the buffers that cover it, in block order.
#pragma omp for schedule(static)
    for (std::size_t j = 0; j < n; ++j) {
      Vec3 f = force[j];
      Vec3 t = torque[j];
      const std::size_t own = j / kRows;
      for (std::size_t blk = 0; blk <= own; ++blk) {
        if (blockEnd[blk] <= j) continue;
        const std::size_t q = blockOffset[blk] + (j - blk * kRows);
        f += bufF[q];
        t += bufT[q];
      }
      force[j] = f;
      torque[j] = t;
    }
    reports[static_cast<std::size_t>(omp_get_thread_num())] = local;
  }
  // Combine in thread order; the worst overlap is unique up to ties, broken by ball index.
  OverlapReport total;
  for (const auto& r : reports) {
    total.contacts += r.contacts;
    total.wallContacts += r.wallContacts;
    if (r.ratio > total.ratio || (r.ratio == total.ratio && r.ratio > 0.0 && r.ball < total.ball)) {
      const long c = total.contacts, wc = total.wallContacts;
      total = r;
      total.contacts = c;
      total.wallContacts = wc;
    }
  }
  return total;
}

}  // namespace armorflow::dem
