#pragma once
#include <vector>
#include <utility>
#include <span>
// Closed-form volumes used by the porosity methods: sphere ∩ axis-aligned box, spherical cap,
// lens of two spheres. Plain functions of plain values (lengths in m, volumes in m³).
//
// sphereBoxVolume: exact (to rounding) volume of a ball inside a box, by inclusion–exclusion over
// the box's corners of the "upper orthant" volume vol{x ≥ a, y ≥ b, z ≥ c} ∩ ball, which reduces by
// reflection to the corner volume Q(a, b, c), a, b, c ≥ 0. Q is the integral over z of the area of
// a disc ∩ quadrant, integrated in closed form (derivation in docs/porosity.md; cf. Strobl,
// Formella & Pöschel 2016, J. Comput. Phys. 311:158–172, "Exact calculation of the overlap volume
// of spheres and mesh elements").
#include <Eigen/Core>

namespace armorflow::dem {

// Volume of a unit ball inside the corner {x ≥ a, y ≥ b, z ≥ c}, a, b, c ≥ 0.
double unitBallCornerVolume(double a, double b, double c);

// Volume of a unit ball inside {x ≥ a, y ≥ b, z ≥ c}; any argument may be -infinity (no bound).
double unitBallUpperOrthantVolume(double a, double b, double c);

// Volume of the ball (centre, radius) inside the box [lo, hi] (m³).
double sphereBoxVolume(const Eigen::Vector3d& centre, double radius, const Eigen::Vector3d& lo,
                       const Eigen::Vector3d& hi);

// Volume of the cap of a ball of radius r cut off by a plane at distance d from its centre
// (the part beyond the plane), d in [-r, r] (m³): π h² (3r − h) / 3, h = r − d.
double sphereCapVolume(double radius, double distance);

// Volume of the intersection of two balls with centre distance d (m³), e.g. Weisstein,
// "Sphere–Sphere Intersection", MathWorld: π (r1+r2−d)² (d² + 2d r2 − 3r2² + 2d r1 + 6 r1 r2 −
// 3r1²) / (12 d).
double sphereSphereOverlapVolume(double r1, double r2, double d);

// On the line parallel to x through (y, z), the parts of the chord [a, e] of one ball that lie
// inside the balls `others` (centres, radii indexed by `others`); appended to `pieces` (unsorted,
// possibly overlapping). Used by the line sampling of intra-clump overlaps.
void chordOverlapPieces(double y, double z, double a, double e,
                        const std::vector<std::size_t>& others,
                        std::span<const Eigen::Vector3d> centres, std::span<const double> radii,
                        std::vector<std::pair<double, double>>& pieces);

}  // namespace armorflow::dem
