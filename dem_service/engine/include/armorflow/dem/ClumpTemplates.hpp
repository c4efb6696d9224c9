#pragma once
// Procedural clump templates for armour stones.
//
// A template is generated in three steps:
//  1. Body: an irregular convex polyhedron, the intersection of 30 half-spaces whose planes touch
//     (or cut up to 12 % into) the ellipsoid with semi-axes 1 : I/L : S/L at random points, plus
//     the six axis planes; so the stone has flat facets and the category's axis ratios.
//  2. Balls: greedy maximal coverage. Candidates are the interior points of a lattice (16 along
//     the long axis) with their inscribed radius (distance to the nearest facet, exact for a
//     convex polyhedron); each step adds the candidate ball covering most not-yet-covered lattice
//     points, among those with a radius ≥ 0.3 × the largest inscribed radius.
//  3. Frame and scale: mass properties of the union (MassProperties.hpp, overlaps once), balls
//     moved to the principal frame (centre of mass at 0, long axis ≈ x), scaled to unit volume, so
//     that a stone of nominal diameter Dn is the template scaled by Dn (volume Dn³).
#include <cstddef>
#include <cstdint>
#include <vector>

#include "armorflow/dem/StoneShapes.hpp"
#include "armorflow/dem/Types.hpp"

namespace armorflow::dem {

struct ClumpTemplate {
  StoneShape shape = StoneShape::Compact;
  std::vector<BallSpec> balls;  // principal frame, centre of mass at 0, union volume 1 (m³)
  Vec3 extents{0, 0, 0};        // L ≥ I ≥ S: extents of the ball union along its principal axes
  double outerRadius = 0.0;     // largest |centre| + radius
  double intermediateOverLong() const { return extents.y() / extents.x(); }
  double shortOverLong() const { return extents.z() / extents.x(); }
  double shortOverIntermediate() const { return extents.z() / extents.y(); }
};

// One template of `shape` with `ballCount` balls (1 … 100), reproducible for a seed.
ClumpTemplate makeClumpTemplate(StoneShape shape, int ballCount, std::uint64_t seed);

// `perShape` templates of each category (platy, elongated, compact, in that order), seeds derived
// from `seed`.
std::vector<ClumpTemplate> makeClumpTemplateSet(int ballCount, int perShape, std::uint64_t seed);

// Extents (L, I, S, sorted descending) of a set of balls along the axes of its frame.
Vec3 ballUnionExtents(const std::vector<BallSpec>& balls);

}  // namespace armorflow::dem
