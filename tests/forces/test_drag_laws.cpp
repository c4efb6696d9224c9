// Drag correlations against values computed by hand from the published formulas (the numbers
// below were evaluated independently in double precision from the formulas quoted in
// DragLaws.hpp / shared/reference/README.md). Tolerance: 1e-12 relative unless stated (the only
// differences are operation order), except where a limit or a published rounded value is compared.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "armorflow/common/Error.hpp"
#include "armorflow/fluid/DragLawRegistry.hpp"
#include "armorflow/fluid/DragLaws.hpp"

using namespace armorflow;
using namespace armorflow::fluid;

namespace {
constexpr double kRho = 1000.0, kMu = 1e-3, kD = 1e-3;  // water, 1 mm sphere
constexpr double kPi = std::numbers::pi;
void expectRel(double actual, double expected, double tol) {
  EXPECT_NEAR(actual, expected, tol * std::abs(expected)) << "expected " << expected;
}
// Slip speed giving particle Reynolds number Re for the 1 mm sphere in water.
double slipFor(double Re) { return Re * kMu / (kRho * kD); }
}  // namespace

TEST(SchillerNaumann, TabulatedCd) {
  expectRel(schillerNaumannCd(0.1), 247.4012061455429, 1e-12);
  expectRel(schillerNaumannCd(1.0), 27.6, 1e-12);
  expectRel(schillerNaumannCd(10.0), 4.151065940489262, 1e-12);
  expectRel(schillerNaumannCd(100.0), 1.0917310910948732, 1e-12);
  expectRel(schillerNaumannCd(1000.0), 0.438288140019997, 1e-12);
  EXPECT_DOUBLE_EQ(schillerNaumannCd(1000.1), 0.44);
  EXPECT_DOUBLE_EQ(schillerNaumannCd(2e5), 0.44);
}

TEST(SchillerNaumann, ForceMatchesCdDefinition) {
  // F = Cd ρ (π d²/4) |w| w / 2 at Re = 100 and Re = 5000 (Newton regime).
  for (double Re : {100.0, 5000.0}) {
    const double w = slipFor(Re);
    const Vec3 f = schillerNaumannDragForce(1.0, kD, kRho, kMu, Vec3(0, 0, w));
    expectRel(f.z(), 0.5 * schillerNaumannCd(Re) * kRho * kPi * kD * kD / 4 * w * w, 1e-12);
    EXPECT_EQ(f.x(), 0.0);
  }
}

TEST(SchillerNaumann, StokesLimitAtLowRe) {
  // Cd·Re/24 = 1 + 0.15 Re^0.687 → 1: at Re = 1e-4 the ratio to Stokes is 1 + 2.6e-4.
  for (double Re : {1e-4, 1e-6}) {
    const double w = slipFor(Re);
    const double ratio = schillerNaumannDragCoefficient(1.0, kD, kRho, kMu, w) /
                         stokesDragCoefficient(1.0, kD, kRho, kMu, w);
    EXPECT_NEAR(ratio, 1.0 + 0.15 * std::pow(Re, 0.687), 1e-12);
    EXPECT_NEAR(ratio, 1.0, 3e-4);
  }
  // Zero slip stays finite and equals Stokes.
  expectRel(schillerNaumannDragCoefficient(1.0, kD, kRho, kMu, 0.0), 3 * kPi * kMu * kD, 1e-14);
}

TEST(DiFelice, ChiValues) {
  // χ = 3.7 − 0.65 exp(−(1.5 − log10 Re)²/2): 3.7 as Re → 0, minimum 3.05 at Re = 10^1.5.
  EXPECT_DOUBLE_EQ(diFeliceChi(0.0), 3.7);
  expectRel(diFeliceChi(1e-3), 3.699973957556695, 1e-12);
  expectRel(diFeliceChi(1.0), 3.488975896217073, 1e-12);
  expectRel(diFeliceChi(std::pow(10.0, 1.5)), 3.05, 1e-12);
  expectRel(diFeliceChi(100.0), 3.1263770133200133, 1e-12);
  expectRel(diFeliceChi(std::pow(10.0, 3.5)), 3.612032065896202, 1e-12);
  expectRel(diFeliceChi(1e4), 3.6714409931447856, 1e-12);
}

TEST(DiFelice, TabulatedForces) {
  struct Point {
    double eps, w, force;
  };
  for (const Point& p :
       {Point{0.4, 0.05, 7.54215351403042e-06}, Point{0.6, 0.5, 0.00015668109784323236},
        Point{0.9, 2.0, 0.0010225214021761006}, Point{1.0, 0.01, 1.811695822654269e-07}}) {
    const Vec3 f = diFeliceDragForce(p.eps, kD, kRho, kMu, Vec3(p.w, 0, 0));
    expectRel(f.x(), p.force, 1e-12);
  }
  // Finite at zero slip (Re_p → 0).
  EXPECT_TRUE(std::isfinite(diFeliceDragCoefficient(0.5, kD, kRho, kMu, 0.0)));
  EXPECT_GT(diFeliceDragCoefficient(0.5, kD, kRho, kMu, 0.0), 0.0);
}

TEST(Ergun, ReferenceCheckValue) {
  // shared/reference/README.md: d = 8e-4, ε = 0.4, U = 1e-3, ρ = 1000, μ = 1e-3 → 1338.867 Pa/m
  // (quoted to 7 significant digits: tolerance 5e-4 Pa/m absolute).
  EXPECT_NEAR(ergunPressureGradient(0.4, 8e-4, 1000.0, 1e-3, 1e-3), 1338.867, 5e-4);
}

TEST(Ergun, PerParticleForceMatchesBedPressureDrop) {
  // N spheres in a bed volume V_bed with porosity ε: the drag (model A) plus the pressure-gradient
  // force V_p ΔP/L on every sphere must add up to ΔP/L · V_bed (the momentum balance Ergun's
  // correlation describes). Superficial U = ε (u − v).
  const double eps = 0.4, d = 8e-4, w = 1e-3 / eps;
  const double dpdl = ergunPressureGradient(eps, d, kRho, kMu, eps * w);
  const double vp = sphereVolume(d), vBed = 1.0, nParticles = (1 - eps) * vBed / vp;
  const double perParticle = ergunDragForce(eps, d, kRho, kMu, Vec3(w, 0, 0)).x() + vp * dpdl;
  expectRel(nParticles * perParticle, dpdl * vBed, 1e-12);
  expectRel(ergunDragForce(0.6, kD, kRho, kMu, Vec3(0.5, 0, 0)).x(), 0.0002552544031041707, 1e-12);
  expectRel(ergunDragForce(0.4, kD, kRho, kMu, Vec3(0.05, 0, 0)).x(), 8.18123086872342e-06, 1e-12);
  // ε → 1 stays finite (the (1−ε) of β cancels against V_p/(1−ε)).
  EXPECT_TRUE(std::isfinite(ergunDragCoefficient(1.0, kD, kRho, kMu, 0.1)));
}

TEST(WenYu, TabulatedForces) {
  // Re_ε = 85 (intermediate) and 2850 (Cd = 0.44).
  expectRel(wenYuDragForce(0.85, kD, kRho, kMu, Vec3(0, 0.1, 0)).y(), 6.051453804046653e-06, 1e-12);
  expectRel(wenYuDragForce(0.95, kD, kRho, kMu, Vec3(0, 3.0, 0)).y(), 0.0016924315894682265, 1e-12);
  // ε = 1: the isolated-sphere Schiller–Naumann force.
  expectRel(wenYuDragCoefficient(1.0, kD, kRho, kMu, 0.3),
            schillerNaumannDragCoefficient(1.0, kD, kRho, kMu, 0.3), 1e-12);
}

TEST(Gidaspow, SwitchAtPorosity08FromBothSides) {
  const Vec3 w(0.2, 0, 0);
  const double below = gidaspowDragForce(0.8 - 1e-9, kD, kRho, kMu, w).x();
  const double above = gidaspowDragForce(0.8 + 1e-9, kD, kRho, kMu, w).x();
  expectRel(below, 4.057890513341185e-05, 1e-8);  // Ergun side (hand value at ε = 0.8 − 1e-9)
  expectRel(above, 2.009411985643273e-05, 1e-8);  // Wen–Yu side
  EXPECT_DOUBLE_EQ(below, ergunDragForce(0.8 - 1e-9, kD, kRho, kMu, w).x());
  EXPECT_DOUBLE_EQ(above, wenYuDragForce(0.8 + 1e-9, kD, kRho, kMu, w).x());
  EXPECT_DOUBLE_EQ(gidaspowDragForce(0.8, kD, kRho, kMu, w).x(),
                   wenYuDragForce(0.8, kD, kRho, kMu, w).x());
  expectRel(gidaspowDragForce(0.79, kD, kRho, kMu, w).x(), 4.082744883146229e-05, 1e-12);
  expectRel(gidaspowDragForce(0.81, kD, kRho, kMu, w).x(), 1.9581804632567614e-05, 1e-12);
}

TEST(HuilinGidaspow, SmoothBlend) {
  EXPECT_NEAR(huilinGidaspowBlend(0.8), 0.5, 1e-14);
  expectRel(huilinGidaspowBlend(0.7), 0.9878797699802696, 1e-12);
  expectRel(huilinGidaspowBlend(0.9), 0.012120230019730394, 1e-12);
  const Vec3 w(0.2, 0, 0);
  expectRel(huilinGidaspowDragForce(0.7, kD, kRho, kMu, w).x(), 4.31797611956736e-05, 1e-12);
  expectRel(huilinGidaspowDragForce(0.8, kD, kRho, kMu, w).x(), 3.0336512508765328e-05, 1e-12);
  expectRel(huilinGidaspowDragForce(0.9, kD, kRho, kMu, w).x(), 1.60108021164705e-05, 1e-12);
  // Continuous across 0.8 (relative jump over 2e-9 in ε below 1e-6).
  const double lo = huilinGidaspowDragForce(0.8 - 1e-9, kD, kRho, kMu, w).x();
  const double hi = huilinGidaspowDragForce(0.8 + 1e-9, kD, kRho, kMu, w).x();
  EXPECT_NEAR(lo, hi, 1e-6 * lo);
}

TEST(DragLawRegistry, EveryLawIsFiniteAndOpposesSlip) {
  for (const auto& law : dragLawRegistry()) {
    for (double eps : {0.2, 0.45, 0.8, 1.0})
      for (double w : {0.0, 1e-6, 0.1, 2.5}) {
        const double beta = law.coefficient(eps, 0.109, kRho, kMu, w);
        EXPECT_TRUE(std::isfinite(beta)) << law.name << " eps " << eps << " w " << w;
        EXPECT_GE(beta, 0.0) << law.name;
      }
    EXPECT_FALSE(law.description.empty());
  }
  EXPECT_EQ(findDragLaw("di_felice").coefficient, &diFeliceDragCoefficient);
}

TEST(DragLawRegistry, UnknownNameListsValidOnes) {
  try {
    findDragLaw("difelice");
    FAIL() << "no throw";
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), ExitCode::Config);
    const std::string m = e.what();
    EXPECT_NE(m.find("'difelice'"), std::string::npos) << m;
    for (const auto& name : dragLawNames()) EXPECT_NE(m.find(name), std::string::npos) << m;
  }
}
