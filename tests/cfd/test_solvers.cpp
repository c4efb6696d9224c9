// Pressure-correction solvers of the registry on a variable-coefficient 7-point system with solid
// cells and Dirichlet rows, against a direct sparse LU solution (tolerance 1e-6 relative), and the
// registries' error messages.
#include <gtest/gtest.h>

#include <Eigen/Sparse>
#include <Eigen/SparseLU>
#include <random>

#include "armorflow/cfd/ConvectionScheme.hpp"
#include "armorflow/cfd/PressureSolver.hpp"
#include "armorflow/cfd/TurbulenceModel.hpp"
#include "armorflow/common/Error.hpp"

using namespace armorflow::cfd;

namespace {

PoissonSystem makeSystem(int nx, int ny, int nz, bool dirichlet) {
  PoissonSystem A;
  A.resize({nx, ny, nz});
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> c(0.1, 10.0), b(-1, 1);
  auto solid = [&](int i, int j, int k) {
    return i > nx / 3 && i < nx / 2 && j < ny / 2 && k >= 0;
  };
  for (int k = 0; k < nz; ++k)
    for (int j = 0; j < ny; ++j)
      for (int i = 0; i < nx; ++i) {
        if (solid(i, j, k)) continue;
        const long p = A.idx(i, j, k);
        if (i + 1 < nx && !solid(i + 1, j, k)) A.cx[p] = c(rng);
        if (j + 1 < ny && !solid(i, j + 1, k)) A.cy[p] = c(rng);
        if (nz > 1 && k + 1 < nz && !solid(i, j, k + 1)) A.cz[p] = c(rng);
        A.b[p] = b(rng);
      }
  for (int k = 0; k < nz; ++k)
    for (int j = 0; j < ny; ++j)
      for (int i = 0; i < nx; ++i) {
        if (solid(i, j, k)) continue;
        const long p = A.idx(i, j, k);
        double d = A.cx[p] + A.cx[p - 1] + A.cy[p] + A.cy[p - A.s[1]];
        if (nz > 1) d += A.cz[p] + A.cz[p - A.s[2]];
        if (dirichlet && i == nx - 1) d += 2.0;
        A.diag[p] = d;
      }
  A.singular = !dirichlet;
  return A;
}

std::vector<double> direct(const PoissonSystem& A) {
  std::vector<int> row(A.size, -1);
  int n = 0;
  for (std::size_t i = 0; i < A.size; ++i)
    if (A.diag[i] > 0) row[i] = n++;
  std::vector<Eigen::Triplet<double>> t;
  Eigen::VectorXd b(n);
  const std::vector<double>* cs[3] = {&A.cx, &A.cy, &A.cz};
  for (std::size_t i = 0; i < A.size; ++i) {
    if (row[i] < 0) continue;
    t.emplace_back(row[i], row[i], A.diag[i]);
    b[row[i]] = A.b[i];
    for (int d = 0; d < 3; ++d) {
      const double c = (*cs[d])[i];
      if (c == 0) continue;
      const int r2 = row[i + static_cast<std::size_t>(A.s[static_cast<std::size_t>(d)])];
      t.emplace_back(row[i], r2, -c);
      t.emplace_back(r2, row[i], -c);
    }
  }
  Eigen::SparseMatrix<double> M(n, n);
  M.setFromTriplets(t.begin(), t.end());
  Eigen::SparseLU<Eigen::SparseMatrix<double>> lu(M);
  Eigen::VectorXd x = lu.solve(b);
  std::vector<double> out(A.size, 0.0);
  for (std::size_t i = 0; i < A.size; ++i)
    if (row[i] >= 0) out[i] = x[row[i]];
  return out;
}

}  // namespace

TEST(PressureSolvers, AllRegistryEntriesMatchDirectSolve) {
  for (bool three : {false, true}) {
    PoissonSystem A = three ? makeSystem(17, 12, 9, true) : makeSystem(41, 30, 1, true);
    const auto ref = direct(A);
    double nref = 0;
    for (double v : ref) nref = std::max(nref, std::abs(v));
    for (const auto& e : pressureSolverRegistry()) {
      PoissonSystem B = A;
      std::vector<double> x(A.size, 0.0);
      const auto st = e.make()->solve(B, x, 1e-10, 5000);
      double err = 0;
      for (std::size_t i = 0; i < x.size(); ++i) err = std::max(err, std::abs(x[i] - ref[i]));
      EXPECT_LT(err, 1e-6 * nref) << e.name << (three ? " 3D" : " 2D") << " iterations "
                                  << st.iterations;
    }
  }
}

TEST(PressureSolvers, SingularSystemsGiveZeroMeanSolutions) {
  PoissonSystem A = makeSystem(33, 33, 1, false);
  for (const auto& e : pressureSolverRegistry()) {
    PoissonSystem B = A;
    std::vector<double> x(A.size, 0.0);
    const auto st = e.make()->solve(B, x, 1e-8, 5000);
    std::vector<double> r;
    const double res = B.residual(x, r);
    EXPECT_LT(res, 2e-8 * st.initialResidual) << e.name;  // of the projected right-hand side
    double mean = 0, n = 0;
    for (std::size_t i = 0; i < x.size(); ++i)
      if (B.diag[i] > 0) {
        mean += x[i];
        n += 1;
      }
    EXPECT_NEAR(mean / n, 0.0, 1e-12) << e.name;
  }
}

TEST(Registries, UnknownNamesListTheValidOnes) {
  try {
    makePressureSolver("gamg");
    FAIL();
  } catch (const armorflow::Error& e) {
    EXPECT_EQ(e.code(), armorflow::ExitCode::Config);
    EXPECT_NE(std::string(e.what()).find("mgcg, mg, pcg-ic, pcg-jacobi"), std::string::npos)
        << e.what();
  }
  EXPECT_THROW(findConvectionScheme("bogus"), armorflow::Error);
  EXPECT_THROW(makeTurbulenceModel("k-omega"), armorflow::Error);
  EXPECT_EQ(findConvectionScheme("quick").faceValue(0.0, 1.0, 2.0), 1.5);  // linear exact
}
