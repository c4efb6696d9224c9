#pragma once
// A contact model computes the contact force and torque on every ball from the Verlet lists and
// updates the contact history. Implementations are listed in ContactModelRegistry; each applies the
// plain force laws of ContactLaws.hpp inside one loop over the lists.
#include <cstdint>
#include <string_view>

#include "armorflow/dem/BallArrays.hpp"
#include "armorflow/dem/ContactParams.hpp"
#include "armorflow/dem/VerletList.hpp"
#include "armorflow/dem/WallSet.hpp"

namespace armorflow::dem {

// The worst overlap of a force evaluation, relative to the smaller radius (for the stability
// check).
struct OverlapReport {
  double ratio = 0.0;         // overlap / min(r_i, r_j)  (ball–wall: overlap / r_i)
  std::uint32_t ball = 0;     // i
  std::uint32_t partner = 0;  // j or wall index
  bool wall = false;
  long contacts = 0;      // touching ball–ball pairs
  long wallContacts = 0;  // touching ball–wall pairs
};

class ContactModel {
 public:
  ContactModel(const ContactParams& stone, const ContactParams& wall, bool rolling)
      : stone_(stone), wall_(wall), rolling_(rolling) {}
  virtual ~ContactModel() = default;
  ContactModel(const ContactModel&) = delete;
  ContactModel& operator=(const ContactModel&) = delete;

  virtual std::string_view name() const = 0;
  // Sets BallArrays::force/torque of every ball (contacts only) for positions at t and velocities
  // at the half step, advancing the history by dt (s).
  virtual OverlapReport computeForces(BallArrays& balls, const WallSet& walls, VerletList& list,
                                      double dt, int threads) = 0;

  const ContactParams& stoneParams() const { return stone_; }  // stone–stone
  const ContactParams& wallParams() const { return wall_; }    // stone–wall
  bool rollingResistance() const { return rolling_; }

 protected:
  ContactParams stone_;
  ContactParams wall_;
  bool rolling_;
};

}  // namespace armorflow::dem
