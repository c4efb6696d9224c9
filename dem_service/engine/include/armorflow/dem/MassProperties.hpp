#pragma once
// Mass properties of a union of overlapping balls (a clump), overlaps counted once.
//
// Method: adaptive octree over the bounding cube. A cell is classified with the signed-distance
// bound d(x) = min_i(|x − c_i| − r_i) at its centre: if some ball contains the whole cell it is
// inside, if no ball reaches it it is outside; both are integrated exactly (volume, first and
// second moments of a cube). Cells cut by the surface are refined down to the leaf size h and the
// leaf is counted by its centre (midpoint rule). Only leaves within half a cell diagonal of the
// surface can be wrong, so
//     |V_h − V| ≤ Σ_boundary leaves h³ = volumeErrorBound     (rigorous, O(A h), A the area);
// the same leaves bound the moment errors (inertiaErrorBound). The observed error is far below the
// bound (midpoint errors cancel along a smooth surface, ≈ O(h²)); volumeErrorEstimate is the
// difference to the same integral with leaves of size 2h, a practical error estimate.
#include <vector>

#include "armorflow/dem/Types.hpp"

namespace armorflow::dem {

struct MassProperties {
  double volume = 0.0;           // m³
  Vec3 centroid{0.0, 0.0, 0.0};  // m, in the frame of the ball list
  Mat3 inertiaPerDensity;  // m⁵, ∫(|r|² 1 − r rᵀ) dV about the centroid (× ρ = kg·m²)
  double volumeErrorBound = 0.0;     // m³, rigorous bound on |volume error|
  double volumeErrorEstimate = 0.0;  // m³, |V_h − V_2h|
  double inertiaErrorBound = 0.0;    // m⁵, rigorous bound on every element of inertiaPerDensity
  long leafCount = 0;                // boundary leaves evaluated (cost)
};

// Exact properties of one ball of radius r centred at the origin: V = 4/3 π r³,
// J = 2/5 r² V on the diagonal.
MassProperties sphereMassProperties(double radius);

// Octree integration of the union of balls with leaf size h ≤ (smallest radius) / cellsPerRadius.
// A single ball is returned analytically (no integration).
MassProperties unionMassProperties(const std::vector<BallSpec>& balls, int cellsPerRadius = 128);

}  // namespace armorflow::dem
