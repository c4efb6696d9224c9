#pragma once
// Linear solvers for the pressure-correction system (PoissonSystem), selectable by name.
// Registry (checked-in table, PressureSolver.cpp):
//   mgcg        conjugate gradients preconditioned by one aggregation-multigrid V-cycle (default)
//   mg          aggregation-multigrid V-cycles as a stand-alone solver
//   pcg-ic      Eigen ConjugateGradient + IncompleteCholesky (assembled CSR matrix)
//   pcg-jacobi  Eigen ConjugateGradient + diagonal preconditioner
#include <memory>
#include <string>
#include <vector>

#include "armorflow/cfd/PoissonSystem.hpp"

namespace armorflow::cfd {

struct LinearSolveStats {
  int iterations = 0;
  double initialResidual = 0.0;  // ||b - A x0||_2
  double finalResidual = 0.0;    // ||b - A x||_2
};

class PressureSolver {
 public:
  virtual ~PressureSolver() = default;
  // Solves A x = b to ||r|| <= relTol ||r0|| (or maxIter); x is the initial guess on entry.
  // For singular systems b is projected to zero mean first and x returned with zero mean.
  virtual LinearSolveStats solve(PoissonSystem& sys, std::vector<double>& x, double relTol,
                                 int maxIter) = 0;
  virtual const char* name() const = 0;
};

struct PressureSolverEntry {
  const char* name;
  std::unique_ptr<PressureSolver> (*make)();
  const char* description;
};

const std::vector<PressureSolverEntry>& pressureSolverRegistry();
// Throws armorflow::Error(ExitCode::Config) listing valid names for an unknown name.
std::unique_ptr<PressureSolver> makePressureSolver(const std::string& name);
std::vector<std::string> pressureSolverNames();

}  // namespace armorflow::cfd
