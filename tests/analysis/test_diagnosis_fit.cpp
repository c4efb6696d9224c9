// The numerics of the diagnosis on analytic models (no runs): the monotone cubic surrogate,
// the bounded 1-D fit and its curvature uncertainty against the closed-form weighted least
// squares, cross-validation, the chi-square distribution against tabulated quantiles; the
// catalogue of candidate extensions for the test configs; the run cache with a fake runner.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <random>

#include "../integration/Process.hpp"
#include "armorflow/analysis/DiagnosisFit.hpp"
#include "armorflow/analysis/ModelExtensions.hpp"
#include "armorflow/analysis/RunCache.hpp"
#include "armorflow/common/Error.hpp"
#include "armorflow/coupling/RunSettings.hpp"

using namespace armorflow;
using namespace armorflow::analysis;
namespace fs = std::filesystem;
namespace t = armorflow::testing;

namespace {

// Records p_i(theta) = a_i + b_i theta, measured at theta = truth plus optional noise.
struct Linear {
  std::vector<double> a, b;
  RecordSet set;
  Linear(std::size_t n, double truth, double noise, unsigned seed, int folds) {
    std::mt19937_64 rng(seed);
    std::normal_distribution<double> normal(0, 1);
    for (std::size_t i = 0; i < n; ++i) {
      a.push_back(0.1 * static_cast<double>(i));
      b.push_back(1.0 + 0.05 * static_cast<double>(i % 7));
      const double s = 0.02 + 0.001 * static_cast<double>(i % 5);
      set.sigma.push_back(s);
      set.measured.push_back(a[i] + b[i] * truth + noise * s * normal(rng));
      set.fold.push_back(static_cast<int>(i) % folds);
    }
    set.folds = folds;
  }
  std::vector<double> operator()(double th) const {
    std::vector<double> p(a.size());
    for (std::size_t i = 0; i < a.size(); ++i) p[i] = a[i] + b[i] * th;
    return p;
  }
  // Weighted least squares in closed form.
  double wls() const {
    double sxy = 0, sxx = 0;
    for (std::size_t i = 0; i < a.size(); ++i) {
      const double w = 1 / (set.sigma[i] * set.sigma[i]);
      sxy += w * b[i] * (set.measured[i] - a[i]);
      sxx += w * b[i] * b[i];
    }
    return sxy / sxx;
  }
  double wlsSigma() const {
    double sxx = 0;
    for (std::size_t i = 0; i < a.size(); ++i) sxx += b[i] * b[i] / (set.sigma[i] * set.sigma[i]);
    return 1 / std::sqrt(sxx);
  }
};

}  // namespace

TEST(DiagnosisFit, SurrogateIsExactAtTheRunsMonotoneBetweenAndLinearForTwo) {
  // Two records: y = x^3 (monotone) and a step-like response; values at 4 uneven points.
  const std::vector<double> x{0.0, 0.1, 0.5, 1.0};
  std::vector<std::vector<double>> y;
  for (double v : x) y.push_back({v * v * v, v < 0.3 ? 0.0 : 1.0});
  const Surrogate s(x, y);
  for (std::size_t j = 0; j < x.size(); ++j) {
    EXPECT_DOUBLE_EQ(s(x[j])[0], y[j][0]);
    EXPECT_DOUBLE_EQ(s(x[j])[1], y[j][1]);
  }
  double prev0 = -1, prev1 = -1;
  for (int k = 0; k <= 200; ++k) {
    const auto v = s(k / 200.0);
    EXPECT_GE(v[0], prev0 - 1e-15) << "not monotone at " << k / 200.0;
    EXPECT_GE(v[1], prev1 - 1e-15);
    EXPECT_GE(v[1], 0.0);  // no overshoot of the step (Fritsch-Carlson)
    EXPECT_LE(v[1], 1.0);
    prev0 = v[0];
    prev1 = v[1];
  }
  // Two points: the straight line, also beyond them; order of the points does not matter.
  const Surrogate line({2.0, 1.0}, {{5.0}, {3.0}});
  EXPECT_NEAR(line(1.5)[0], 4.0, 1e-14);
  EXPECT_NEAR(line(3.0)[0], 7.0, 1e-14);
  EXPECT_NEAR(line(0.0)[0], 1.0, 1e-14);
  // A linear response through any number of points is reproduced exactly.
  const Surrogate lin({0.0, 0.3, 0.35, 1.0}, {{1.0}, {1.6}, {1.7}, {3.0}});
  EXPECT_NEAR(lin(0.7)[0], 2.4, 1e-12);
}

TEST(DiagnosisFit, BoundedFitAndCurvatureMatchClosedFormLeastSquares) {
  Linear m(40, 0.3, 1.0, 5, 5);
  const Predictor p = [&](double t) { return m(t); };
  const ParameterFit f = fitParameter(m.set, p, -1.0, 2.0);
  EXPECT_NEAR(f.value, m.wls(), 1e-7);
  EXPECT_FALSE(f.atBound);
  EXPECT_NEAR(f.chi2, chiSquare(m.set, m(m.wls())), 1e-9);
  EXPECT_NEAR(curvatureSigma(m.set, p, f.value, -1.0, 2.0), m.wlsSigma(), 1e-9 * m.wlsSigma());
  // Within 3 sigma of the truth (the noise is N(0, sigma^2)).
  EXPECT_NEAR(f.value, 0.3, 3 * m.wlsSigma());
  // A minimum outside the bounds ends at the bound.
  const ParameterFit b = fitParameter(m.set, p, 0.5, 2.0);
  EXPECT_NEAR(b.value, 0.5, 1e-9);
  EXPECT_TRUE(b.atBound);
  // An insensitive model has an infinite uncertainty.
  const Predictor flat = [&](double) { return m(0.0); };
  EXPECT_TRUE(std::isinf(curvatureSigma(m.set, flat, 0.3, 0.0, 1.0)));
}

TEST(DiagnosisFit, CrossValidationPredictsEachFoldFromTheOthers) {
  Linear m(50, 0.3, 1.0, 9, 5);
  const Predictor p = [&](double t) { return m(t); };
  const CrossValidation cv = crossValidate(m.set, p, -1.0, 2.0);
  ASSERT_EQ(cv.foldValues.size(), 5u);
  // Each fold value is the closed-form fit without that fold.
  for (int k = 0; k < 5; ++k) {
    double sxy = 0, sxx = 0;
    for (std::size_t i = 0; i < m.set.size(); ++i) {
      if (m.set.fold[i] == k) continue;
      const double w = 1 / (m.set.sigma[i] * m.set.sigma[i]);
      sxy += w * m.b[i] * (m.set.measured[i] - m.a[i]);
      sxx += w * m.b[i] * m.b[i];
    }
    EXPECT_NEAR(cv.foldValues[static_cast<std::size_t>(k)], sxy / sxx, 1e-7);
  }
  // Held out is worse than in sample, and about n for pure noise (n = 50: 50 +- 3 sqrt(100)).
  const double inSample = chiSquare(m.set, m(m.wls()));
  EXPECT_GT(cv.heldOutChi2, inSample);
  EXPECT_LT(cv.heldOutChi2, 50 + 30);
  // The jackknife spread estimates the standard error of the fit (within a factor of 2 here).
  EXPECT_GT(cv.spread, 0.5 * m.wlsSigma());
  EXPECT_LT(cv.spread, 2.0 * m.wlsSigma());
  // A model without a parameter is its own held-out prediction.
  const auto fixed = m(0.25);
  const CrossValidation f = crossValidateFixed(m.set, fixed);
  EXPECT_DOUBLE_EQ(f.heldOutChi2, chiSquare(m.set, fixed));
  EXPECT_TRUE(f.foldValues.empty());
}

TEST(DiagnosisFit, VuongStatisticSeparatesTheCloserModel) {
  Linear m(200, 0.3, 1.0, 13, 5);
  const auto truth = m(0.3), off = m(0.3 + 0.5 * 0.02);  // about half a sigma off everywhere
  const double v = vuongStatistic(m.set, truth, off);
  EXPECT_GT(
      v, 3.0);  // the true model is closer, clearly (expected about sqrt(200) * 0.125 / 0.5 = 3.5)
  EXPECT_NEAR(vuongStatistic(m.set, off, truth), -v, 1e-12);
  EXPECT_DOUBLE_EQ(vuongStatistic(m.set, truth, truth), 0.0);
  EXPECT_NEAR(normalQuantile(0.99), 2.326348, 1e-6);
}

TEST(DiagnosisFit, ChiSquareDistributionMatchesTables) {
  // Tabulated quantiles (e.g. Abramowitz & Stegun table 26.8).
  EXPECT_NEAR(chiSquareQuantile(0.95, 1), 3.841459, 1e-5);
  EXPECT_NEAR(chiSquareQuantile(0.99, 1), 6.634897, 1e-5);
  EXPECT_NEAR(chiSquareQuantile(0.95, 10), 18.307038, 1e-5);
  EXPECT_NEAR(chiSquareSurvival(3.841459, 1), 0.05, 1e-6);
  EXPECT_NEAR(chiSquareSurvival(100, 100), 0.481191, 1e-5);
  EXPECT_DOUBLE_EQ(chiSquareSurvival(0, 3), 1.0);
  EXPECT_DOUBLE_EQ(chiSquareSurvival(std::numeric_limits<double>::infinity(), 3), 0.0);
  // The diagnosis threshold for 15 candidates at alpha = 0.01: 1 - 6.67e-4.
  EXPECT_NEAR(chiSquareQuantile(1 - 0.01 / 15, 1), 11.58, 0.01);
}

TEST(ModelExtensions, CatalogueForTheSettlingCase) {
  const auto base = config::Document::load(t::src("tests/analysis/configs/settle.yaml"));
  const auto all = candidatesFor(base);
  for (const char* name :
       {"drag_factor", "drag_law=stokes", "drag_law=schiller_naumann", "turbulence=k-epsilon",
        "turbulence=mixing-length", "roughness.zmin", "lift", "bed_lift", "added_mass", "history",
        "wall_correction", "rolling_resistance", "turbulent_dispersion", "stone_density",
        "instrument_gain", "instrument_offset"})
    EXPECT_NE(findCandidate(all, name), nullptr) << name;
  EXPECT_EQ(findCandidate(all, "drag_law=di_felice"), nullptr);  // the configured law
  EXPECT_EQ(findCandidate(all, "turbulence=laminar"), nullptr);
  // Laminar: no wall functions, no k.
  EXPECT_NE(
      findCandidate(all, "roughness.zmin")->notApplicable.find("cfd.turbulence.model is laminar"),
      std::string::npos);
  EXPECT_NE(findCandidate(all, "turbulent_dispersion")
                ->notApplicable.find("needs the turbulent kinetic energy"),
            std::string::npos);
  // Nested parameters: the baseline value, bounds around it; switches have one degree of freedom.
  const Candidate* rho = findCandidate(all, "stone_density");
  ASSERT_TRUE(rho->parameter);
  EXPECT_DOUBLE_EQ(*rho->parameter->neutral, 2650.0);
  EXPECT_DOUBLE_EQ(rho->parameter->lower, 0.75 * 2650);
  EXPECT_DOUBLE_EQ(rho->parameter->upper, 1.25 * 2650);
  EXPECT_EQ(rho->degreesOfFreedom(), 1);
  EXPECT_EQ(findCandidate(all, "history")->degreesOfFreedom(), 1);
  EXPECT_EQ(findCandidate(all, "roughness.zmin")->degreesOfFreedom(), 2);  // smooth is not ks -> 0
  const Candidate* am = findCandidate(all, "added_mass");
  EXPECT_DOUBLE_EQ(*am->parameter->neutral, 0.0);
  // Lift: the Saffman-Mei law times C_L, enabled with C_L = 0 is the baseline.
  const Candidate* lift = findCandidate(all, "lift");
  ASSERT_TRUE(lift->parameter);
  EXPECT_EQ(lift->cause, "coupling.forces.lift.coefficient");
  EXPECT_DOUBLE_EQ(*lift->parameter->neutral, 0.0);
  EXPECT_DOUBLE_EQ(lift->parameter->upper, 4.0);
  EXPECT_EQ(lift->degreesOfFreedom(), 1);
  const auto l = lift->apply(base, 1.5);
  EXPECT_TRUE(l.at("coupling.forces.lift.enabled").as<bool>());
  EXPECT_DOUBLE_EQ(l.at("coupling.forces.lift.coefficient").as<double>(), 1.5);
  // Bed lift: the same shape around its law's C_L = 0.2.
  const Candidate* bedLift = findCandidate(all, "bed_lift");
  ASSERT_TRUE(bedLift->parameter);
  EXPECT_EQ(bedLift->cause, "coupling.forces.bed_lift.coefficient");
  EXPECT_DOUBLE_EQ(*bedLift->parameter->neutral, 0.0);
  EXPECT_DOUBLE_EQ(bedLift->parameter->start, 0.2);
  EXPECT_DOUBLE_EQ(bedLift->parameter->upper, 0.8);
  EXPECT_TRUE(bedLift->apply(base, 0.3).at("coupling.forces.bed_lift.enabled").as<bool>());
  // Every applicable candidate gives a valid config at its start and at both bounds.
  for (const auto& c : all) {
    if (!c.notApplicable.empty() || c.kind == ExtensionKind::Instrument) continue;
    std::vector<double> at{0.0};
    if (c.parameter) at = {c.parameter->start, c.parameter->lower, c.parameter->upper};
    for (double v : at)
      EXPECT_NO_THROW(coupling::readRunSettings(c.apply(base, v))) << c.name << " at " << v;
  }
  // Values land in the keys: density of every particle, the walls of the wall correction.
  const auto d = rho->apply(base, 2400.0);
  EXPECT_DOUBLE_EQ(d.at("dem.particles")[0]["density"].as<double>(), 2400.0);
  const auto w = findCandidate(all, "wall_correction")->apply(base, 0.0);
  EXPECT_EQ(w.at("coupling.forces.wall_correction.walls").size(), 6u);  // from dem.walls.planes
  EXPECT_TRUE(w.at("coupling.forces.wall_correction.enabled").as<bool>());
  const auto r = findCandidate(all, "rolling_resistance")->apply(base, 0.2);
  EXPECT_TRUE(r.at("dem.contact.rolling_resistance").as<bool>());
  EXPECT_DOUBLE_EQ(r.at("dem.contact.wall.mu_roll").as<double>(), 0.2);
  // The instrument transforms probe means only.
  const Candidate* gain = findCandidate(all, "instrument_gain");
  EXPECT_DOUBLE_EQ(gain->transform(Quantity::MeanSpeed, 0.5, 0.1), 0.55);
  EXPECT_DOUBLE_EQ(gain->transform(Quantity::ParticlePosition, 0.5, 0.1), 0.5);
  // The table lists every family.
  const std::string table = catalogueMarkdown();
  for (const auto& f : extensionRegistry())
    EXPECT_NE(table.find("| `" + f.name + "` |"), std::string::npos) << f.name;
}

TEST(ModelExtensions, CatalogueForTheChannelWithATurbulenceClosure) {
  const auto base = config::Document::load(t::src("tests/analysis/configs/channel.yaml"));
  const auto all = candidatesFor(base);
  EXPECT_NE(findCandidate(all, "turbulence=laminar"), nullptr);
  EXPECT_EQ(findCandidate(all, "turbulence=mixing-length"), nullptr);
  // Wall faces only: xmin inlet, xmax outlet, zmax free-slip have no wall law.
  EXPECT_EQ(findCandidate(all, "roughness.xmin"), nullptr);
  EXPECT_EQ(findCandidate(all, "roughness.zmax"), nullptr);
  const Candidate* bed = findCandidate(all, "roughness.zmin");
  ASSERT_NE(bed, nullptr);
  EXPECT_TRUE(bed->notApplicable.empty());
  EXPECT_DOUBLE_EQ(bed->parameter->lower, 0.05 / 100);
  EXPECT_DOUBLE_EQ(bed->parameter->upper, 0.1);
  EXPECT_TRUE(findCandidate(all, "turbulent_dispersion")->notApplicable.empty());
}

TEST(ModelExtensions, CatalogueWithoutStones) {
  // profile.yaml: a channel with probes and no particles. Everything that acts on stones says
  // why it cannot act (and costs no screening run); the flow candidates remain.
  const auto base = config::Document::load(t::src("tests/analysis/configs/profile.yaml"));
  const auto all = candidatesFor(base);
  std::vector<std::string> applicable;
  for (const auto& c : all) {
    if (c.notApplicable.empty()) {
      applicable.push_back(c.name);
    } else {
      EXPECT_EQ(c.notApplicable, "acts on stones and the config has none (dem.particles is empty)")
          << c.name;
    }
  }
  EXPECT_EQ(applicable,
            (std::vector<std::string>{"turbulence=laminar", "turbulence=k-epsilon",
                                      "roughness.zmin", "instrument_gain", "instrument_offset"}));
  for (const char* name :
       {"drag_factor", "drag_law=stokes", "lift", "bed_lift", "added_mass", "history",
        "wall_correction", "rolling_resistance", "turbulent_dispersion", "stone_density"})
    EXPECT_FALSE(findCandidate(all, name)->notApplicable.empty()) << name;
}

namespace {
class CountingRunner : public ModelRunner {
 public:
  int runs = 0;
  ModelRun run(const config::Document&, const std::string& dir) override {
    ++runs;
    fs::create_directories(dir);
    std::ofstream(fs::path(dir) / "status.txt") << "state: finished\nexit_code: 0\nmessage: ok\n";
    ModelRun r;
    r.dir = dir;
    return r;
  }
};
}  // namespace

TEST(RunCache, ReusesRunsOfTheSameConfigAndBuildOnly) {
  const std::string dir = t::tempDir("diag-cache");
  const auto base = config::Document::load(t::src("tests/analysis/configs/settle.yaml"));
  const auto other = config::Document::fromString(base.dump() + "\n", "x", {"fluid.viscosity=0.4"});
  CountingRunner runner;
  {
    RunCache c(runner, dir, "build A");
    EXPECT_FALSE(c.run(base, "baseline").reused);
    EXPECT_TRUE(c.run(base, "baseline").reused);
    EXPECT_FALSE(c.run(other, "viscosity 0.4").reused);
    EXPECT_EQ(runner.runs, 2);
    EXPECT_EQ(c.runsMade(), 2);
    EXPECT_EQ(c.runsReused(), 1);
  }
  {
    RunCache again(runner, dir, "build A");  // from disk
    const CachedRun r = again.run(base, "baseline");
    EXPECT_TRUE(r.reused);
    EXPECT_EQ(runner.runs, 2);
    EXPECT_EQ(t::readFile(r.run.dir + "/overrides.txt"), "baseline\n");
  }
  {
    RunCache rebuilt(runner, dir, "build B");
    EXPECT_FALSE(rebuilt.run(base, "baseline").reused);
    EXPECT_EQ(runner.runs, 3);
    rebuilt.prune();  // the two runs of build A go
    std::size_t dirs = 0;
    for (const auto& e : fs::directory_iterator(dir)) dirs += e.is_directory() ? 1 : 0;
    EXPECT_EQ(dirs, 1u);
  }
}
