// The simulated side on real runs of tests/integration/configs/tiny.yaml (about 1.5 s each):
// extraction agrees with scripts/flume_report.py, synthetic data are seeded and carry the ADV
// noise, the calibration recovers a known inlet velocity, and bad keys, bounds and records are
// refused before any run.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <regex>

#include "../integration/Process.hpp"
#include "armorflow/analysis/Calibration.hpp"
#include "armorflow/analysis/MeasuredFile.hpp"
#include "armorflow/analysis/SimulatedRecords.hpp"
#include "armorflow/analysis/Synthesis.hpp"
#include "armorflow/common/Error.hpp"

using namespace armorflow;
using namespace armorflow::analysis;
namespace fs = std::filesystem;
namespace t = armorflow::testing;

namespace {

const std::string kTiny = t::src("tests/integration/configs/tiny.yaml");
const std::string kKey = "flow.steps[1].velocity";  // the second step's inlet velocity, 0.5 m/s in tiny.yaml
constexpr double kTrue = 0.62;                        // m/s, the value the synthetic data are made with

#define EXPECT_HAS(text, part) EXPECT_NE((text).find(part), std::string::npos) << "output: " << (text)

// A number from calibration.json: the first "<name>": value after `after`.
double jsonNumber(const std::string& text, const std::string& after, const std::string& name) {
  const auto at = text.find(after);
  const std::regex re("\"" + name + "\": (-?[0-9.eE+-]+)");
  std::smatch m;
  const std::string rest = text.substr(at == std::string::npos ? 0 : at);
  if (!std::regex_search(rest, m, re)) return std::nan("");
  return std::stod(m[1]);
}

// Synthetic data made once for the whole suite (a run each).
class Synthetic : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new std::string(t::tempDir("analysis-synth"));
    ProcessRunner runner(t::bin("armorflow"));
    const auto base = config::Document::load(kTiny);
    for (const double scale : {0.0, 1.0}) {
      SynthOptions o;
      o.effectKey = kKey;
      o.magnitude = kTrue;
      o.seed = 11;
      o.noiseScale = scale;
      o.runDir = *dir_ + (scale == 0 ? "/clean-run" : "/noisy-run");
      writeMeasured(synthesize(base, o, runner), *dir_ + (scale == 0 ? "/clean.h5" : "/noisy.h5"));
    }
  }
  static void TearDownTestSuite() { delete dir_; }
  static std::string* dir_;
};
std::string* Synthetic::dir_ = nullptr;

}  // namespace

TEST(SimulatedRecords, AgreeWithFlumeReportOnARealRun) {
  const std::string dir = t::tempDir("analysis-agree");
  ProcessRunner runner(t::bin("armorflow"));
  // At 0.62 m/s in the second step stones move (at tiny.yaml's 0.5 m/s none moves by 0.25 Dn50).
  const auto run = runner.run(withValues(config::Document::load(kTiny), {kKey}, {kTrue}), dir + "/run");
  ASSERT_EQ(run.exitCode, 0) << run.message;
  ExtractOptions o;
  o.caseName = "tiny";
  const MeasuredData sim = extractSimulated(dir + "/run", o);
  ASSERT_EQ(sim.heightDifferences.size(), 2u);  // tiny.yaml has two flow steps
  ASSERT_EQ(sim.probes.size(), 4u);             // two probes per step
  writeMeasured(sim, dir + "/sim.h5");
  const auto r = t::run({"/usr/bin/python3", t::src("scripts/flume_report.py"), dir + "/run", "--no-plots"}, dir);
  ASSERT_EQ(r.code, 0) << r.err;
  // Every shared quantity agrees: probe mean and std of |u|, counts, height differences (mm vs m).
  const std::string check = dir + "/agree.py";
  std::ofstream(check) << R"(import sys, h5py, numpy as np
a = h5py.File(sys.argv[1]); s = h5py.File(sys.argv[2])
pv = s['probe_velocities']; step = pv['step'][:]; name = [n.decode() for n in pv['probe'][:]]
dc = s['displaced_counts']; moved = 0; relief = 0.0
assert sorted(a['steps'], key=int) == ['1', '2'], list(a['steps'])
for k in a['steps']:
    g = a['steps'][k]; K = int(k)
    for i, n in enumerate(x.decode() for x in g['names'][:]):
        row = [j for j in range(len(step)) if step[j] == K and name[j] == n]
        assert len(row) == 1, (k, n)
        for ours, theirs in (('mean_speed', 'probe_mean'), ('speed_fluctuation', 'probe_std')):
            d = abs(pv[ours][row[0]] - g[theirs][i])
            assert d <= 1e-12 * max(1.0, abs(g[theirs][i])), (k, n, ours, d)
    th = g['displaced_counts'].attrs['thresholds']
    for t, c in zip(th, g['displaced_counts'][:]):
        row = [j for j in range(len(dc['step'])) if dc['step'][j] == K and dc['threshold'][j] == t]
        assert len(row) == 1 and dc['count'][row[0]] == c, (k, t, c)
        assert abs(dc['dn50'][row[0]] - g['displaced_counts'].attrs['dn50']) < 1e-15
        moved += c
    hs = s['height_differences/tiny/' + k]; ha = g['height_difference'][:] / 1000.0
    ho = hs['height_difference'][:]
    assert ho.shape == ha.shape, (ho.shape, ha.shape)
    assert abs(hs.attrs['x0'] - g['height_difference'].attrs['x0']) < 1e-15
    assert abs(hs.attrs['y0'] - g['height_difference'].attrs['y0']) < 1e-15
    assert np.array_equal(np.isnan(ho), np.isnan(ha))
    assert np.nanmax(np.abs(ho - ha)) <= 1e-12, np.nanmax(np.abs(ho - ha))
    relief += np.nansum(np.abs(ho))
assert moved > 0 and relief > 0, (moved, relief)   # the comparison is not of zeros only
print('agree')
)";
  const auto c = t::run({"/usr/bin/python3", check, dir + "/run/analysis.h5", dir + "/sim.h5"}, dir);
  EXPECT_EQ(c.code, 0) << c.out << c.err;
  EXPECT_HAS(c.out, "agree");
  // The pieces of the definitions.
  EXPECT_DOUBLE_EQ(median({3.0, 1.0, 2.0, 10.0}), 2.5);
  EXPECT_EQ(flowStepEnds({{"0", 0, 1}, {"1", 1, 3}, {"2", 2, 4}, {"3", 3, 4}, {"4", 4, 1}, {"5", 5, 4}}),
            (std::vector<std::size_t>{3}));  // the settle after a pre-flow only is no step end
}

TEST_F(Synthetic, NoiseIsSeededAndAsStated) {
  const MeasuredData clean = readMeasured(*dir_ + "/clean.h5");
  const MeasuredData noisy = readMeasured(*dir_ + "/noisy.h5");
  EXPECT_EQ(noisy.notes.at("synth_effect"), kKey);
  EXPECT_EQ(noisy.notes.at("noise_seed"), "11");
  EXPECT_HAS(noisy.notes.at("noise_model"), "0.025 m/s");
  ASSERT_EQ(clean.probes.size(), 4u);
  ASSERT_EQ(noisy.probes.size(), 4u);
  double maxZ = 0;
  for (std::size_t i = 0; i < 4; ++i) {
    // Same model run (deterministic), so the difference is the noise alone.
    const double sigma = advUncertainty(*clean.probes[i].meanSpeed);
    EXPECT_DOUBLE_EQ(*noisy.probes[i].uncertainty, sigma);
    EXPECT_DOUBLE_EQ(*clean.probes[i].uncertainty, sigma);
    const double z = (*noisy.probes[i].meanSpeed - *clean.probes[i].meanSpeed) / sigma;
    EXPECT_LT(std::fabs(z), 5.0);
    maxZ = std::max(maxZ, std::fabs(z));
  }
  EXPECT_GT(maxZ, 0.01);  // noise was added
  // The same seed gives the same noise, another seed other noise.
  MeasuredData a = clean, b = clean, c = clean;
  addProbeNoise(a, 11, 1.0);
  addProbeNoise(b, 11, 1.0);
  addProbeNoise(c, 12, 1.0);
  EXPECT_EQ(*a.probes[2].meanSpeed, *b.probes[2].meanSpeed);
  EXPECT_EQ(*a.probes[2].meanSpeed, *noisy.probes[2].meanSpeed);
  EXPECT_NE(*a.probes[2].meanSpeed, *c.probes[2].meanSpeed);
  // The second step is faster than the first in the synthetic data (0.62 vs 0.3 m/s inlet).
  EXPECT_GT(*clean.probes[2].meanSpeed, 1.5 * *clean.probes[0].meanSpeed);
}

TEST_F(Synthetic, ScanRegionSeesTheFloorWhereNoStoneIsAndHeightNoiseIsSeeded) {
  // The default grid covers the balls, NaN where no scan has a stone; a scan region is the whole
  // scanned bed: the same values where the default has data, 0 (floor minus floor) elsewhere.
  ExtractOptions o;
  o.caseName = "tiny";
  o.thresholds.clear();
  o.probes = false;
  o.gridSpacing = 0.01;
  const MeasuredData plain = extractSimulated(*dir_ + "/clean-run", o);
  ASSERT_FALSE(plain.heightDifferences.empty());
  const auto& p = plain.heightDifferences.back();
  // Two points more on every side, and the lattice of multiples of the spacing.
  const double nx = static_cast<double>(p.nx), ny = static_cast<double>(p.ny);
  const ScanRegion region =
      scanRegion(p.x0 - 0.015, p.y0 - 0.02, p.x0 + 0.01 * (nx + 1), p.y0 + 0.01 * (ny + 1), 0.01);
  EXPECT_NEAR(region.x0, p.x0 - 0.02, 1e-12);
  EXPECT_EQ(region.nx, p.nx + 4);
  EXPECT_EQ(region.ny, p.ny + 4);
  o.region = region;
  const MeasuredData scanned = extractSimulated(*dir_ + "/clean-run", o);
  ASSERT_EQ(scanned.heightDifferences.size(), plain.heightDifferences.size());
  const auto& g = scanned.heightDifferences.back();
  EXPECT_EQ(g.nx, region.nx);
  std::size_t stones = 0, floor = 0;
  for (std::size_t j = 0; j < g.ny; ++j)
    for (std::size_t i = 0; i < g.nx; ++i) {
      ASSERT_FALSE(std::isnan(g.at(i, j))) << i << ", " << j;
      const bool inside = i >= 2 && j >= 2 && i - 2 < p.nx && j - 2 < p.ny;
      const double before = inside ? p.at(i - 2, j - 2) : std::nan("");
      if (std::isnan(before)) {
        EXPECT_EQ(g.at(i, j), 0.0);
        ++floor;
      } else {
        EXPECT_NEAR(g.at(i, j), before, 1e-15);
        ++stones;
      }
    }
  EXPECT_GT(stones, 0u);
  EXPECT_GT(floor, 0u);
  // A measured file with such grids asks for that region (the diagnosis then compares every
  // point however far a candidate's stones move).
  const ExtractOptions like = optionsLike(scanned, "tiny");
  ASSERT_TRUE(like.region);
  EXPECT_NEAR(like.region->x0, region.x0, 1e-15);
  EXPECT_EQ(like.region->nx, region.nx);
  EXPECT_EQ(like.region->ny, region.ny);
  // Laser-scan noise: seeded, only where there are data, its sigma stated.
  MeasuredData a = plain, b = plain;
  addHeightNoise(a, 5, 0.002, 1.0);
  addHeightNoise(b, 5, 0.002, 1.0);
  double sum2 = 0;
  std::size_t n = 0;
  for (std::size_t q = 0; q < p.values.size(); ++q) {
    const double v = a.heightDifferences.back().values[q];
    EXPECT_EQ(std::isnan(v), std::isnan(p.values[q]));
    if (std::isnan(v)) continue;
    EXPECT_EQ(v, b.heightDifferences.back().values[q]);
    sum2 += (v - p.values[q]) * (v - p.values[q]);
    ++n;
  }
  ASSERT_GT(n, 30u);
  const double count = static_cast<double>(n);
  EXPECT_NEAR(std::sqrt(sum2 / count), 0.002, 0.002 * 4 / std::sqrt(2.0 * count));
  EXPECT_EQ(a.heightDifferences.back().uncertainty, 0.002);
}

TEST_F(Synthetic, CalibrationRecoversTheInletVelocityFromNoiseFreeData) {
  const std::string out = *dir_ + "/cal-clean";
  const auto r = t::run({t::bin("armorflow"), "calibrate", kTiny, "--measured", *dir_ + "/clean.h5", "--key",
                         kKey + "=0.3:0.8", "--fit", "mean_speed", "--max-runs", "15", "--out", out},
                        *dir_);
  ASSERT_EQ(r.code, 0) << r.out << r.err;
  const std::string json = t::readFile(out + "/calibration.json");
  const double fitted = jsonNumber(json, "\"keys\"", "fitted");
  const double before = jsonNumber(json, "\"before\"", "chi2");
  const double after = jsonNumber(json, "\"after\"", "chi2");
  // Started from tiny.yaml's 0.5 m/s; recovered within 0.005 m/s (0.2 of one ADV sigma).
  EXPECT_NEAR(jsonNumber(json, "\"keys\"", "start"), 0.5, 1e-12);
  EXPECT_NEAR(fitted, kTrue, 0.005) << json;
  EXPECT_GT(before, 1.0);
  EXPECT_LT(after, 0.05 * before);
  // Every run is listed and has its directory; at most the budget.
  std::size_t runs = 0;
  for (const auto& e : fs::directory_iterator(out + "/runs")) {
    ++runs;
    EXPECT_TRUE(fs::exists(e.path() / "results.h5")) << e.path();
    EXPECT_TRUE(fs::exists(e.path() / "simulated.h5")) << e.path();
  }
  EXPECT_GE(runs, 3u);
  EXPECT_LE(runs, 15u);
  EXPECT_HAS(json, "\"run\": " + std::to_string(runs - 1) + ", \"dir\"");
  // The table on stdout: a header, one line per run, the result.
  EXPECT_HAS(r.out, "run  flow.steps[1].velocity  chi2  mean_speed_rmse[m/s]  exit  wall[s]");
  EXPECT_HAS(r.out, "\n000  0.5  ");
  EXPECT_HAS(r.out, "fitted (" + std::to_string(runs) + " runs");
  EXPECT_HAS(r.out, "misfit chi2: before ");
}

TEST_F(Synthetic, CalibrationWithNoiseStaysWithinTheFitUncertainty) {
  ProcessRunner runner(t::bin("armorflow"));
  const auto base = config::Document::load(kTiny);
  const MeasuredData noisy = readMeasured(*dir_ + "/noisy.h5");
  CalibrationOptions o;
  o.parameters.push_back(parseParameter(kKey + "=0.3:0.8"));
  o.fit = {Quantity::MeanSpeed};
  o.maxRuns = 12;
  o.outDir = *dir_ + "/cal-noisy";
  o.measuredPath = *dir_ + "/noisy.h5";
  prepareCalibration(base, noisy, o);
  const CalibrationResult r = calibrate(base, noisy, o, runner, nullptr);
  ASSERT_TRUE(r.fitted().ok);
  EXPECT_LE(r.runs.size(), 12u);
  EXPECT_LE(r.fitted().misfit, r.start().misfit);
  // Only the two probes of step 2 depend on the key; their speed follows the inlet velocity with
  // a slope s (from the runs themselves), so sigma_fit = sigma / (s sqrt(2)).
  const MeasuredData clean = readMeasured(*dir_ + "/clean.h5");
  const double sigma = *noisy.probes[2].uncertainty;
  const double slope = (*clean.probes[2].meanSpeed) / kTrue;  // speed ~ proportional to the inlet
  const double sigmaFit = sigma / (slope * std::sqrt(2.0));
  EXPECT_NEAR(r.fitted().values[0], kTrue, 3 * sigmaFit) << "sigma_fit " << sigmaFit;
  // chi2 at the fit is about the noise: 4 records, 1 fitted key; far below 4 * 3^2.
  EXPECT_LT(r.fitted().misfit, 36.0);
}

TEST_F(Synthetic, CalibrateRefusesBadKeysBoundsAndRecordsBeforeAnyRun) {
  const std::string out = *dir_ + "/cal-refused";
  auto calibrate = [&](const std::vector<std::string>& extra, const std::string& measured) {
    std::vector<std::string> argv{t::bin("armorflow"), "calibrate", kTiny, "--measured", measured, "--out", out};
    argv.insert(argv.end(), extra.begin(), extra.end());
    return t::run(argv, *dir_);
  };
  const std::string clean = *dir_ + "/clean.h5";
  auto r = calibrate({"--key", "dem.contact.stone.muu=0.3:0.9"}, clean);
  EXPECT_EQ(r.code, 2) << r.err;
  EXPECT_HAS(r.err, "unknown config key 'dem.contact.stone.muu' (did you mean 'dem.contact.stone.mu'?)");
  r = calibrate({"--key", "dem.contact.stone.mu=0.3:200"}, clean);
  EXPECT_EQ(r.code, 2);
  EXPECT_HAS(r.err, "--key dem.contact.stone.mu=0.3:200: bound 200 is outside the schema range [0, 100] of dem.contact.stone.mu");
  r = calibrate({"--key", kKey + "=0.6:0.8"}, clean);
  EXPECT_EQ(r.code, 2);
  EXPECT_HAS(r.err, "the start value 0.5 (from " + kTiny + ") is outside the bounds");
  r = calibrate({"--key", "flow.steps[5].velocity=0.3:0.8"}, clean);
  EXPECT_EQ(r.code, 2);
  EXPECT_HAS(r.err, "config key 'flow.steps[5].velocity': " + kTiny + " has 2 items in 'flow.steps'");
  r = calibrate({"--key", "dem.threads=1:4"}, clean);
  EXPECT_EQ(r.code, 2);
  EXPECT_HAS(r.err, "config key 'dem.threads' is an integer in [1, 1024]; only number keys can be fitted");
  r = calibrate({"--key", "dem.contact.stone.mu"}, clean);
  EXPECT_EQ(r.code, 1);
  EXPECT_HAS(r.err, "expected KEY=LOWER:UPPER");
  r = calibrate({"--key", kKey + "=0.3:0.8", "--algorithm", "simplex"}, clean);
  EXPECT_EQ(r.code, 1);
  EXPECT_HAS(r.err, "unknown algorithm 'simplex' (expected one of: bobyqa, cobyla, neldermead, sbplx)");
  // A measured probe that the config does not have.
  MeasuredData m = readMeasured(clean);
  m.probes[3].probe = "999-999";
  writeMeasured(m, *dir_ + "/foreign.h5");
  r = calibrate({"--key", kKey + "=0.3:0.8"}, *dir_ + "/foreign.h5");
  EXPECT_EQ(r.code, 2);
  EXPECT_HAS(r.err, "probe '999-999' (case 'tiny', step 2) is not a probe of " + kTiny + " (cfd.probes: 010-010, 010-015)");
  // A measured file that is not valid at all.
  std::ofstream(*dir_ + "/bad.h5") << "text";
  r = calibrate({"--key", kKey + "=0.3:0.8"}, *dir_ + "/bad.h5");
  EXPECT_EQ(r.code, 7);
  EXPECT_HAS(r.err, *dir_ + "/bad.h5: cannot be opened as HDF5");
  EXPECT_FALSE(fs::exists(out + "/runs")) << "no run may start";
}

TEST_F(Synthetic, MeasuredCommandsImportCheckExtractAndCompare) {
  const std::string csv = *dir_ + "/probes.csv";
  std::ofstream(csv) << "# case: tiny\nstep,probe,x [m],y [m],z [m],speed [m/s],uncertainty [m/s]\n"
                        "2,010-010,0.2,0.1,0.1,0.60,0.026\n2,010-015,0.3,0.1,0.15,0.58,-0.026\n";
  auto r = t::run({t::bin("armorflow"), "measured", "import", csv, "--out", *dir_ + "/csv.h5"}, *dir_);
  EXPECT_EQ(r.code, 2);
  EXPECT_HAS(r.err, csv + ":4 (uncertainty): value -0.026 m/s: negative uncertainty");
  EXPECT_FALSE(fs::exists(*dir_ + "/csv.h5"));
  std::ofstream(csv) << "# case: tiny\nstep,probe,x [m],y [m],z [m],speed [m/s],uncertainty [m/s]\n"
                        "2,010-010,0.2,0.1,0.1,0.60,0.026\n2,010-015,0.3,0.1,0.15,0.58,0.026\n";
  r = t::run({t::bin("armorflow"), "measured", "import", csv, "--out", *dir_ + "/csv.h5"}, *dir_);
  ASSERT_EQ(r.code, 0) << r.err;
  r = t::run({t::bin("armorflow"), "measured", "check", *dir_ + "/csv.h5"}, *dir_);
  EXPECT_EQ(r.code, 0);
  EXPECT_HAS(r.out, "valid armorflow-measured version 1; 2 probe-velocity records");
  // Compare with the run the clean data came from: residuals = simulated - measured.
  r = t::run({t::bin("armorflow"), "measured", "compare", *dir_ + "/csv.h5", *dir_ + "/clean-run", "--residuals",
              *dir_ + "/res.csv"},
             *dir_);
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_HAS(r.out, "mean_speed");
  const MeasuredData clean = readMeasured(*dir_ + "/clean.h5");
  const double r0 = *clean.probes[2].meanSpeed - 0.60, r1 = *clean.probes[3].meanSpeed - 0.58;
  const std::string res = t::readFile(*dir_ + "/res.csv");
  std::smatch m;
  ASSERT_TRUE(std::regex_search(res, m, std::regex("mean_speed,\"case tiny step 2 probe 010-010 speed\",m/s,[^,]+,[^,]+,([^,]+),")));
  EXPECT_NEAR(std::stod(m[1]), r0, 1e-9);
  const double chi2 = (r0 * r0 + r1 * r1) / (0.026 * 0.026);
  std::ostringstream want;
  want.precision(6);
  want << chi2;
  EXPECT_HAS(r.out, want.str());
  // extract writes the run's records in the same format.
  r = t::run({t::bin("armorflow"), "measured", "extract", *dir_ + "/clean-run", "--out", *dir_ + "/ex.h5", "--like",
              *dir_ + "/csv.h5"},
             *dir_);
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_EQ(readMeasured(*dir_ + "/ex.h5").probes.size(), 4u);
}
