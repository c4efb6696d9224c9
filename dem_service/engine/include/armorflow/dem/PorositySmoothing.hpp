#pragma once
// Conservative Gaussian smoothing of cell fields (solid volume, solid momentum) on the CFD grid.
// Separable: along each axis every cell scatters its value to the cells within 3σ with weights
// w_k = Φ((k + ½) h / σ) − Φ((k − ½) h / σ) (the Gaussian integrated over the target cell; Φ the
// normal CDF; truncated at 3σ and renormalised to sum 1); weight
// that would leave the grid is mirrored back at the wall. So the sum over the grid is conserved
// exactly (to rounding) and a uniform field stays uniform. Equivalent to diffusion D t = σ² / 2
// with no-flux boundaries (Sun & Xiao 2015, Int. J. Multiphase Flow 72:233, "Diffusion-based
// coarse graining in hybrid continuum–discrete solvers").
#include <Eigen/Core>
#include <span>

#include "armorflow/common/GridSpec.hpp"

namespace armorflow::dem {

// Smooths `values` (one per cell, index i + nx (j + ny k)) in place. sigma in m; ≤ 0: no change.
void smoothConservative(const GridSpec& grid, double sigma, std::span<double> values);
void smoothConservative(const GridSpec& grid, double sigma, std::span<Eigen::Vector3d> values);

}  // namespace armorflow::dem
