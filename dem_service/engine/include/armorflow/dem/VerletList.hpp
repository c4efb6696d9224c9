#pragma once
// Neighbour search: a cell list (cells ≥ 2 r_max + skin) builds Verlet lists of ball pairs within
// r_i + r_j + skin and of ball–wall pairs within r_i + skin; they are rebuilt only when some ball
// has moved more than skin/2 since the last build, so no contact can be missed in between. O(N).
//
// Ball–ball list: a half list (i < j, balls of the same body excluded) in CSR form, each row
// sorted by j. Contact history (shear force, rolling moment) lives in arrays parallel to the list
// and is keyed by the pair: on a rebuild each (i, j) present before keeps its history (merge of the
// old and new sorted rows), new pairs start from zero. A pair that separates has zero history, so
// dropping it loses nothing.
//
// Deterministic forces with any thread count: rows are grouped in fixed blocks of kBlockRows
// consecutive balls (fixed by the ball count, not by the threads). A block's rows write their own
// force directly and accumulate the partners' (j's) shares in the block's buffer, which covers
// balls [block start, blockEnd); afterwards every ball adds the buffers that cover it in block
// order. Every sum has a fixed order, so 1 and 2 threads give bit-identical results, and the
// buffers are local in memory like the partners' positions.
#include <cstddef>
#include <cstdint>
#include <vector>

#include "armorflow/dem/BallArrays.hpp"
#include "armorflow/dem/WallSet.hpp"

namespace armorflow::dem {

// One entry of the contact history (for state save/restore), keyed by the pair.
struct ContactHistory {
  std::uint32_t ball;     // i
  std::uint32_t partner;  // j (ball) or wall index
  bool wall;
  Vec3 shear;  // N, shear spring force on ball i
  Vec3 roll;   // N·m, rolling moment on ball i
};

class VerletList {
 public:
  explicit VerletList(double skin = 0.0) : skin_(skin) {}

  void setSkin(double skin) {
    skin_ = skin;
    invalidate();
  }
  double skin() const { return skin_; }
  void setThreads(int threads) { threads_ = threads; }
  // Forces a rebuild at the next check (balls added or removed).
  void invalidate() { valid_ = false; }
  bool needsRebuild(const BallArrays& balls) const;
  // Rebuilds both lists from the current positions, carrying the history over.
  void build(const BallArrays& balls, const WallSet& walls);
  long buildCount() const { return builds_; }

  // Non-zero history of every listed pair, sorted by (ball, wall, partner).
  std::vector<ContactHistory> history() const;
  // Sets the history of listed pairs from entries (after build()); entries not listed are an error
  // (they would be touching pairs, which are always listed).
  void setHistory(const std::vector<ContactHistory>& entries);

  // ---- the lists (read by the contact models) ----
  std::vector<std::uint32_t> pairBegin;  // row i: [pairBegin[i], pairBegin[i+1])
  std::vector<std::uint32_t> pairJ;
  std::vector<Vec3> pairShear;  // history: shear force on i, N
  std::vector<Vec3> pairRoll;   // history: rolling moment on i, N·m
  // 1 if the pair touched at the last force evaluation: a pair that stops touching has its history
  // cleared once (pairs that stay apart cost no writes).
  std::vector<std::uint8_t> pairTouching;
  static constexpr std::size_t kBlockRows = 2048;
  std::vector<std::uint32_t> blockEnd;   // block k covers balls [k kBlockRows, blockEnd[k])
  std::vector<std::size_t> blockOffset;  // start of block k's buffer in blockForce/blockTorque
  std::vector<Vec3> blockForce;          // per step: partners' force shares, N
  std::vector<Vec3> blockTorque;         // per step: partners' torque shares, N·m
  std::vector<std::uint32_t> wallBegin;  // row i of the ball–wall list
  std::vector<std::uint32_t> wallId;
  std::vector<Vec3> wallShear;
  std::vector<Vec3> wallRoll;

 private:
  double skin_;
  int threads_ = 1;
  bool valid_ = false;
  long builds_ = 0;
  std::vector<Vec3> reference_;  // positions at the last build
};

}  // namespace armorflow::dem
