#pragma once
// Porosity (fluid volume fraction) and cell-averaged solid velocity of a set of balls on the CFD
// grid. Plain inputs (spans), so every method is testable without the DEM engine.
//
//   PorositySettings s;            // method "exact", min porosity 0.05, no smoothing
//   PorosityResult r = computePorosity(grid, balls, s);
//
// Pipeline: a porosity method (PorosityMethod.hpp: "centre", "exact", "volume") deposits each
// ball's solid volume into cells; optional Gaussian smoothing of width σ (PorositySmoothing.hpp)
// redistributes solid volume and solid momentum conservatively; porosity ε = 1 − V_s / V_cell is
// clamped to [ε_min, 1] (counted, warned); the solid velocity is the volume-weighted mean of the
// ball-centre velocities v + ω × (x_ball − x_body).
// References: PFC3D CCFD coarse-grid scheme (seed paper, §3.1: ε_min = 5 %); Xiao & Sun 2011,
// Commun. Comput. Phys. 9:297 (diffusion-based averaging); Strobl et al. 2016 (exact overlap).
#include <Eigen/Core>
#include <cstddef>
#include <span>
#include <string>
#include <vector>

#include "armorflow/common/GridSpec.hpp"

namespace armorflow {
class Logger;
}

namespace armorflow::dem {

// The balls, as structure-of-arrays views. Only centre and radius are required.
struct PorosityBalls {
  std::span<const Eigen::Vector3d> centre;  // m, per ball
  std::span<const double> radius;           // m, per ball (≤ 0: ignored)
  // Body (clump) index per ball; empty: each ball is its own body. Balls of one body may overlap;
  // their common volume is counted once.
  std::span<const int> body;
  // Velocity, either per ball ...
  std::span<const Eigen::Vector3d> ballVelocity;  // m/s, per ball
  // ... or per body (used when ballVelocity is empty): v_ball = v + ω × (x_ball − x_body).
  std::span<const Eigen::Vector3d> bodyPosition;         // m, centre of mass per body
  std::span<const Eigen::Vector3d> bodyVelocity;         // m/s, per body
  std::span<const Eigen::Vector3d> bodyAngularVelocity;  // rad/s, per body (empty: 0)
  // Each ball's share of its body's solid volume (m³): its volume minus the parts shared with
  // lower-indexed balls of the same body (sum over a body = the union volume). Rigid bodies keep
  // it constant, so compute it once with ownedBallVolumes() and pass it in; empty: computed on
  // every call (cost ∝ overlapping pairs × samplesPerRadius²).
  std::span<const double> ballVolume;
};

struct PorositySettings {
  std::string method = "exact";   // a name of porosityMethods() (PorosityMethod.hpp)
  double minPorosity = 0.05;      // [-], porosity is clamped to at least this (PFC3D: 0.05)
  double smoothingLength = 0.0;   // m, standard deviation σ of the Gaussian kernel; 0: off
  double samplesPerRadius = 8.0;  // [-], line-sampling density for overlaps (r / line spacing)
};

struct PorosityResult {
  std::vector<double> porosity;                // [-], per cell, in [minPorosity, 1]
  std::vector<Eigen::Vector3d> solidVelocity;  // m/s, per cell (0 where there is no solid)
  std::vector<double> solidVolume;             // m³, per cell, after smoothing, before clamping
  std::size_t clampedCells = 0;                // cells whose porosity was below minPorosity
  double totalSolidVolume = 0.0;   // m³ inside the grid (before clamping; conserved by smoothing)
  double volumeOutsideGrid = 0.0;  // m³ of solid outside the grid (ignored)
  double minPorosityUnclamped = 1.0;  // [-], lowest porosity before clamping (may be < 0)
};

// Porosity and solid velocity on `grid`. Throws armorflow::Error for an unknown method (listing
// the valid names), inconsistent span sizes, a negative or non-finite setting, or a non-finite
// ball centre / radius (naming the ball). Logs one warning on `log` when cells were clamped.
PorosityResult computePorosity(const GridSpec& grid, const PorosityBalls& balls,
                               const PorositySettings& settings);
PorosityResult computePorosity(const GridSpec& grid, const PorosityBalls& balls,
                               const PorositySettings& settings, const Logger& log);

// Each ball's share of its body's union volume (see PorosityBalls::ballVolume), m³. Single balls
// and balls overlapping no lower-indexed ball of their body get 4/3 π r³ exactly; the shared
// parts are integrated by the midpoint rule on lines parallel to x spaced r / samplesPerRadius
// (error of the shared volume ≈ 1 % at 8, 0.3 % at 16; see tests/dem/test_porosity_methods.cpp).
std::vector<double> ownedBallVolumes(const PorosityBalls& balls, double samplesPerRadius = 16.0);

// The logger used by computePorosity() when none is given ("dem.porosity").
const Logger& porosityLogger();

}  // namespace armorflow::dem
