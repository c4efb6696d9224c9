#include "armorflow/cfd/PressureSolver.hpp"

#include <Eigen/IterativeLinearSolvers>
#include <Eigen/Sparse>
#include <cmath>

#include "Parallel.hpp"
#include "armorflow/cfd/MultigridPoisson.hpp"
#include "armorflow/common/Error.hpp"

namespace armorflow::cfd {
namespace {

using detail::deterministicSum;

double dot(const std::vector<double>& a, const std::vector<double>& b) {
  return deterministicSum(a.size(), [&](std::size_t i) { return a[i] * b[i]; });
}

// Removes the mean over active cells (singular systems: the constant is the null space).
void removeMean(const PoissonSystem& A, std::vector<double>& v) {
  const double n =
      deterministicSum(A.size, [&](std::size_t i) { return A.diag[i] > 0 ? 1.0 : 0.0; });
  if (n == 0) return;
  const double m =
      deterministicSum(A.size, [&](std::size_t i) { return A.diag[i] > 0 ? v[i] : 0.0; }) / n;
#pragma omp parallel for schedule(static) if (detail::parallelWorth(A.size))
  for (std::size_t i = 0; i < A.size; ++i)
    if (A.diag[i] > 0) v[i] -= m;
}

void matvec(const PoissonSystem& A, const std::vector<double>& x, std::vector<double>& y) {
  const long sy = A.s[1], sz = A.s[2];
  const bool three = A.is3D();
#pragma omp parallel for collapse(2) schedule(static) if (detail::parallelWorth(A.size))
  for (int k = 0; k < A.n[2]; ++k)
    for (int j = 0; j < A.n[1]; ++j) {
      const long base = A.idx(0, j, k);
      for (int i = 0; i < A.n[0]; ++i) {
        const long p = base + i;
        if (A.diag[p] <= 0.0) {
          y[p] = 0.0;
          continue;
        }
        double a = A.diag[p] * x[p] - A.cx[p] * x[p + 1] - A.cx[p - 1] * x[p - 1] -
                   A.cy[p] * x[p + sy] - A.cy[p - sy] * x[p - sy];
        if (three) a -= A.cz[p] * x[p + sz] + A.cz[p - sz] * x[p - sz];
        y[p] = a;
      }
    }
}

class MgcgSolver final : public PressureSolver {
 public:
  const char* name() const override { return "mgcg"; }
  LinearSolveStats solve(PoissonSystem& A, std::vector<double>& x, double relTol,
                         int maxIter) override {
    LinearSolveStats st;
    if (A.singular) removeMean(A, A.b);
    mg_.setup(A);
    r_.assign(A.size, 0.0);
    z_.assign(A.size, 0.0);
    p_.assign(A.size, 0.0);
    q_.assign(A.size, 0.0);
    st.initialResidual = A.residual(x, r_);
    st.finalResidual = st.initialResidual;
    if (st.initialResidual == 0.0) return st;
    const double target = relTol * st.initialResidual;
    std::fill(z_.begin(), z_.end(), 0.0);
    mg_.vcycle(r_, z_);
    if (A.singular) removeMean(A, z_);
    p_ = z_;
    double rz = dot(r_, z_);
    for (int it = 1; it <= maxIter; ++it) {
      matvec(A, p_, q_);
      const double pq = dot(p_, q_);
      if (!(pq > 0.0)) break;
      const double alpha = rz / pq;
#pragma omp parallel for schedule(static) if (detail::parallelWorth(A.size))
      for (std::size_t i = 0; i < A.size; ++i) {
        x[i] += alpha * p_[i];
        r_[i] -= alpha * q_[i];
      }
      st.iterations = it;
      st.finalResidual = std::sqrt(dot(r_, r_));
      if (st.finalResidual <= target) break;
      std::fill(z_.begin(), z_.end(), 0.0);
      mg_.vcycle(r_, z_);
      if (A.singular) removeMean(A, z_);
      const double rzNew = dot(r_, z_);
      const double beta = rzNew / rz;
      rz = rzNew;
#pragma omp parallel for schedule(static) if (detail::parallelWorth(A.size))
      for (std::size_t i = 0; i < A.size; ++i) p_[i] = z_[i] + beta * p_[i];
    }
    if (A.singular) removeMean(A, x);
    return st;
  }

 private:
  // Over-correction 1.8 (measured optimum for 2x2(x2) aggregation on 129^2 and 64^3 Poisson
  // problems: 7 PCG iterations for a 1e-6 reduction against 27 without it).
  MultigridPoisson mg_{MultigridPoisson::Options{2, 2, 30, 16, 1.8, 1}};
  std::vector<double> r_, z_, p_, q_;
};

class MgSolver final : public PressureSolver {
 public:
  const char* name() const override { return "mg"; }
  LinearSolveStats solve(PoissonSystem& A, std::vector<double>& x, double relTol,
                         int maxIter) override {
    LinearSolveStats st;
    if (A.singular) removeMean(A, A.b);
    mg_.setup(A);
    st.initialResidual = A.residual(x, r_);
    st.finalResidual = st.initialResidual;
    if (st.initialResidual == 0.0) return st;
    for (int it = 1; it <= maxIter; ++it) {
      mg_.vcycle(A.b, x);
      st.iterations = it;
      st.finalResidual = A.residual(x, r_);
      if (st.finalResidual <= relTol * st.initialResidual) break;
    }
    if (A.singular) removeMean(A, x);
    return st;
  }

 private:
  // Over-correction compensates the energy deficit of piecewise-constant prolongation.
  MultigridPoisson mg_{MultigridPoisson::Options{2, 2, 30, 16, 1.6, 1}};
  std::vector<double> r_;
};

template <class Preconditioner>
class EigenCgSolver final : public PressureSolver {
 public:
  explicit EigenCgSolver(const char* n) : name_(n) {}
  const char* name() const override { return name_; }
  LinearSolveStats solve(PoissonSystem& A, std::vector<double>& x, double relTol,
                         int maxIter) override {
    LinearSolveStats st;
    if (A.singular) removeMean(A, A.b);
    st.initialResidual = A.residual(x, r_);
    st.finalResidual = st.initialResidual;
    if (st.initialResidual == 0.0) return st;
    // Map active cells to rows.
    row_.assign(A.size, -1);
    int nrow = 0;
    for (std::size_t i = 0; i < A.size; ++i)
      if (A.diag[i] > 0.0) row_[i] = nrow++;
    std::vector<Eigen::Triplet<double>> t;
    t.reserve(static_cast<std::size_t>(nrow) * 7);
    const long st3[3] = {A.s[0], A.s[1], A.s[2]};
    const std::vector<double>* cs[3] = {&A.cx, &A.cy, &A.cz};
    Eigen::VectorXd b(nrow), x0(nrow);
    for (std::size_t i = 0; i < A.size; ++i) {
      const int r = row_[i];
      if (r < 0) continue;
      t.emplace_back(r, r, A.diag[i]);
      b[r] = A.b[i];
      x0[r] = x[i];
      for (int d = 0; d < 3; ++d) {
        const double c = (*cs[d])[i];
        if (c == 0.0) continue;
        const int r2 = row_[i + static_cast<std::size_t>(st3[d])];
        if (r2 < 0) continue;
        t.emplace_back(r, r2, -c);
        t.emplace_back(r2, r, -c);
      }
    }
    M_.resize(nrow, nrow);
    M_.setFromTriplets(t.begin(), t.end());
    Eigen::ConjugateGradient<Eigen::SparseMatrix<double>, Eigen::Lower | Eigen::Upper,
                             Preconditioner>
        cg;
    cg.setTolerance(relTol * st.initialResidual / std::max(b.norm(), 1e-300));
    cg.setMaxIterations(maxIter);
    cg.compute(M_);
    if (cg.info() != Eigen::Success)
      throw numericalError(std::string("pressure solver '") + name_ +
                           "': preconditioner setup failed");
    Eigen::VectorXd sol = cg.solveWithGuess(b, x0);
    for (std::size_t i = 0; i < A.size; ++i)
      if (row_[i] >= 0) x[i] = sol[row_[i]];
    if (A.singular) removeMean(A, x);
    st.iterations = static_cast<int>(cg.iterations());
    st.finalResidual = A.residual(x, r_);
    return st;
  }

 private:
  const char* name_;
  std::vector<int> row_;
  std::vector<double> r_;
  Eigen::SparseMatrix<double> M_;
};

const std::vector<PressureSolverEntry> kRegistry = {
    {"mgcg", [] { return std::unique_ptr<PressureSolver>(new MgcgSolver()); },
     "CG preconditioned by one symmetric aggregation-multigrid V-cycle (default)"},
    {"mg", [] { return std::unique_ptr<PressureSolver>(new MgSolver()); },
     "aggregation-multigrid V-cycles (over-correction 1.6) as a stand-alone solver"},
    {"pcg-ic",
     [] {
       return std::unique_ptr<PressureSolver>(
           new EigenCgSolver<Eigen::IncompleteCholesky<double>>("pcg-ic"));
     },
     "Eigen ConjugateGradient with IncompleteCholesky on the assembled matrix"},
    {"pcg-jacobi",
     [] {
       return std::unique_ptr<PressureSolver>(
           new EigenCgSolver<Eigen::DiagonalPreconditioner<double>>("pcg-jacobi"));
     },
     "Eigen ConjugateGradient with a diagonal (Jacobi) preconditioner"},
};

}  // namespace

const std::vector<PressureSolverEntry>& pressureSolverRegistry() { return kRegistry; }

std::vector<std::string> pressureSolverNames() {
  std::vector<std::string> n;
  for (const auto& e : kRegistry) n.emplace_back(e.name);
  return n;
}

std::unique_ptr<PressureSolver> makePressureSolver(const std::string& name) {
  std::string valid;
  for (const auto& e : kRegistry) {
    if (name == e.name) return e.make();
    valid += (valid.empty() ? "" : ", ") + std::string(e.name);
  }
  throw configError("unknown pressure solver '" + name + "'; valid: " + valid);
}

}  // namespace armorflow::cfd
