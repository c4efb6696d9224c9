#pragma once
// Aggregation multigrid for PoissonSystem: 2x2(x2) cell agglomeration with piecewise-constant
// prolongation and the Galerkin coarse operator P^T A P, which keeps the 7-point structure, works
// for any cell count (odd counts leave single-cell aggregates), variable coefficients, solid
// cells and Dirichlet rows. Smoother: red-black Gauss-Seidel (OpenMP), symmetric in a V-cycle
// (red-black before, black-red after), so the V-cycle is a valid CG preconditioner.
// Reference for the approach: Braess (1995), "Towards algebraic multigrid for elliptic problems
// of second order", Computing 55:379-393 (aggregation with over-correction).
#include <vector>

#include "armorflow/cfd/PoissonSystem.hpp"

namespace armorflow::cfd {

class MultigridPoisson {
 public:
  struct Options {
    int preSweeps = 2;
    int postSweeps = 2;
    int coarsestSweeps = 30;
    int coarsestCells = 16;
    double correctionScale = 1.0;  // over-correction of the coarse-grid correction
    int gamma = 1;                 // 1 = V-cycle, 2 = W-cycle
  };
  MultigridPoisson() = default;
  explicit MultigridPoisson(const Options& o) : opt_(o) {}
  Options& options() { return opt_; }

  // Builds the hierarchy from the fine system (copies its coefficients).
  void setup(const PoissonSystem& fine);
  // One V-cycle on A x = b (x updated in place; both in the fine padded layout).
  void vcycle(const std::vector<double>& b, std::vector<double>& x);
  int levels() const { return static_cast<int>(levels_.size()); }

 private:
  struct Level {
    PoissonSystem A;
    std::vector<double> x, r;
  };
  void cycle(std::size_t l);
  Options opt_;
  std::vector<Level> levels_;
};

// Red-black Gauss-Seidel sweep over active cells. reverse = black first.
void redBlackSweep(const PoissonSystem& A, const std::vector<double>& b, std::vector<double>& x,
                   bool reverse);

}  // namespace armorflow::cfd
