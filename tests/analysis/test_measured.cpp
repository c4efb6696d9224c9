// Measured-data format: HDF5 round trip, CSV import, every refusal (message text checked), and
// the residual metrics against values computed by hand.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>

#include "TempDir.hpp"
#include "armorflow/analysis/Comparison.hpp"
#include "armorflow/analysis/CsvImport.hpp"
#include "armorflow/analysis/MeasuredFile.hpp"
#include "armorflow/common/Error.hpp"

using namespace armorflow;
using namespace armorflow::analysis;
namespace fs = std::filesystem;

namespace {

std::string tempDir(const std::string& tag) {
  return armorflow::testing::freshTempDir("analysis-" + tag);
}

void writeText(const std::string& path, const std::string& text) {
  std::ofstream out(path);
  out << text;
}

// Runs a python (h5py) snippet on `file` (bound to f, opened r+): how the bad files are made.
void mutate(const std::string& file, const std::string& code) {
  const std::string script = file + ".py";
  writeText(script, "import h5py, numpy as np\nf = h5py.File('" + file + "', 'r+')\n" + code +
                        "\nf.close()\n");
  ASSERT_EQ(std::system(("/usr/bin/python3 " + script).c_str()), 0) << code;
}

MeasuredData sample() {
  MeasuredData d;
  d.source = "test";
  d.notes["operator"] = "unit test";
  ProbeVelocity p;
  p.caseName = "slope11";
  p.step = 1;
  p.probe = "030-080";
  p.flumeMetre = 41.5;
  p.position = {0.3, 0.8, 41.5};
  p.meanVelocity = V3{1.1, -0.05, 0.02};
  p.velocityFluctuation = V3{0.12, 0.05, 0.04};
  p.meanSpeed = 1.12;
  p.speedFluctuation = 0.11;
  p.uncertainty = 0.027;
  d.probes.push_back(p);
  p.step = 2;
  p.probe = "070-040";
  p.meanSpeed = 1.45;
  d.probes.push_back(p);
  HeightDifferenceGrid g;
  g.caseName = "slope11";
  g.step = 1;
  g.x0 = 0.1;
  g.y0 = 0.2;
  g.spacing = 0.005;
  g.nx = 3;
  g.ny = 2;
  g.values = {0.0, -0.01, std::nan(""), 0.002, 0.0, 0.03};
  g.uncertainty = 0.002;
  d.heightDifferences.push_back(g);
  DisplacedCount c;
  c.caseName = "slope11";
  c.step = 2;
  c.threshold = 0.5;
  c.count = 3;
  c.dn50 = 0.109;
  d.counts.push_back(c);
  c.threshold = 1.0;
  c.count = 1;
  d.counts.push_back(c);
  ParticleSeries s;
  s.caseName = "settling";
  s.particle = "sphere1";
  s.time = {0.0, 0.1, 0.2};
  s.position = {{0, 0, 1.0}, {0, 0, 0.95}, {0, 0, 0.87}};
  s.velocity = {{0, 0, 0}, {0, 0, -0.6}, {0, 0, -0.9}};
  s.positionUncertainty = 0.001;
  d.particles.push_back(s);
  return d;
}

// The message of the Error thrown by f (and its exit code), or "" if none.
template <class F>
std::string refusal(F f, ExitCode expected = ExitCode::Config) {
  try {
    f();
  } catch (const Error& e) {
    EXPECT_EQ(static_cast<int>(e.code()), static_cast<int>(expected)) << e.what();
    return e.what();
  }
  return "";
}

#define EXPECT_HAS(text, part) \
  EXPECT_NE((text).find(part), std::string::npos) << "message: " << (text)

}  // namespace

// ------------------------------------------------------------------------------ HDF5 format
TEST(MeasuredFile, RoundTripKeepsEveryRecordAndUnit) {
  const auto dir = tempDir("roundtrip");
  const auto path = dir + "/m.h5";
  const MeasuredData d = sample();
  writeMeasured(d, path);
  const MeasuredData r = readMeasured(path);
  EXPECT_EQ(r.source, "test");
  EXPECT_EQ(r.notes.at("operator"), "unit test");
  ASSERT_EQ(r.probes.size(), 2u);
  EXPECT_EQ(r.probes[1].probe, "070-040");
  EXPECT_EQ(r.probes[1].step, 2);
  EXPECT_DOUBLE_EQ(*r.probes[1].meanSpeed, 1.45);
  EXPECT_DOUBLE_EQ((*r.probes[0].meanVelocity)[1], -0.05);
  EXPECT_DOUBLE_EQ((*r.probes[0].velocityFluctuation)[2], 0.04);
  EXPECT_DOUBLE_EQ(*r.probes[0].flumeMetre, 41.5);
  EXPECT_DOUBLE_EQ(*r.probes[0].uncertainty, 0.027);
  ASSERT_EQ(r.heightDifferences.size(), 1u);
  const auto& g = r.heightDifferences[0];
  EXPECT_EQ(g.nx, 3u);
  EXPECT_EQ(g.ny, 2u);
  EXPECT_DOUBLE_EQ(g.spacing, 0.005);
  EXPECT_DOUBLE_EQ(g.at(1, 0), -0.01);
  EXPECT_TRUE(std::isnan(g.at(2, 0)));
  EXPECT_DOUBLE_EQ(g.at(2, 1), 0.03);
  EXPECT_DOUBLE_EQ(*g.uncertainty, 0.002);
  ASSERT_EQ(r.counts.size(), 2u);
  EXPECT_EQ(r.counts[0].count, 3);
  EXPECT_DOUBLE_EQ(*r.counts[1].dn50, 0.109);
  EXPECT_FALSE(r.counts[0].uncertainty.has_value());
  ASSERT_EQ(r.particles.size(), 1u);
  EXPECT_EQ(r.particles[0].caseName, "settling");
  EXPECT_DOUBLE_EQ(r.particles[0].position[2][2], 0.87);
  EXPECT_DOUBLE_EQ(r.particles[0].velocity[2][2], -0.9);
  EXPECT_DOUBLE_EQ(*r.particles[0].positionUncertainty, 0.001);
  EXPECT_FALSE(r.particles[0].velocityUncertainty.has_value());
  EXPECT_EQ(r.cases(), (std::vector<std::string>{"settling", "slope11"}));
  // Format, version and units are in the file for any reader.
  const auto check = dir + "/check.py";
  writeText(check, "import h5py\nf = h5py.File('" + path +
                       "')\n"
                       "assert f.attrs['format'] in (b'armorflow-measured', 'armorflow-measured')\n"
                       "assert int(f.attrs['version']) == 1\n"
                       "u = lambda p: f[p].attrs['unit'].decode()\n"
                       "assert u('probe_velocities/mean_speed') == 'm/s' and "
                       "u('probe_velocities/position') == 'm'\n"
                       "assert u('displaced_counts/threshold') == 'Dn50'\n"
                       "assert u('height_differences/slope11/1/height_difference') == 'm'\n"
                       "assert u('particle_series/settling/sphere1/time') == 's'\n");
  EXPECT_EQ(std::system(("/usr/bin/python3 " + check).c_str()), 0);
}

TEST(MeasuredFile, RefusesMissingFileAndOtherFormats) {
  const auto dir = tempDir("format");
  EXPECT_HAS(refusal([&] { readMeasured(dir + "/none.h5"); }, ExitCode::Io),
             dir + "/none.h5: file not found");
  writeText(dir + "/text.h5", "not hdf5");
  EXPECT_HAS(refusal([&] { readMeasured(dir + "/text.h5"); }, ExitCode::Io),
             "cannot be opened as HDF5");
  const auto path = dir + "/m.h5";
  writeMeasured(sample(), path);
  mutate(path, "f.attrs['format'] = 'armorflow-results'");
  EXPECT_HAS(refusal([&] { readMeasured(path); }),
             path + ": /: format = 'armorflow-results' (expected 'armorflow-measured')");
}

TEST(MeasuredFile, RefusesUnknownVersion) {
  const auto dir = tempDir("version");
  const auto path = dir + "/m.h5";
  writeMeasured(sample(), path);
  mutate(path, "f.attrs['version'] = 2");
  EXPECT_HAS(refusal([&] { readMeasured(path); }),
             path + ": /: unknown version 2 (this build reads version 1)");
}

TEST(MeasuredFile, RefusesWrongUnitNamingTheDataset) {
  const auto dir = tempDir("unit");
  const auto path = dir + "/m.h5";
  writeMeasured(sample(), path);
  mutate(path, "f['probe_velocities/mean_speed'].attrs['unit'] = 'cm/s'");
  EXPECT_HAS(refusal([&] { readMeasured(path); }),
             path + ": /probe_velocities/mean_speed: wrong unit 'cm/s' (expected 'm/s')");
  writeMeasured(sample(), path);
  mutate(path, "f['height_differences/slope11/1/height_difference'].attrs['unit'] = 'mm'");
  EXPECT_HAS(refusal([&] { readMeasured(path); }),
             "/height_differences/slope11/1/height_difference: wrong unit 'mm' (expected 'm')");
  writeMeasured(sample(), path);
  mutate(path, "del f['particle_series/settling/sphere1/time'].attrs['unit']");
  EXPECT_HAS(refusal([&] { readMeasured(path); }),
             "/particle_series/settling/sphere1/time: no 'unit' attribute (expected unit 's')");
}

TEST(MeasuredFile, RefusesNaNNegativeUncertaintyAndNonMonotonicTime) {
  const auto dir = tempDir("values");
  const auto path = dir + "/m.h5";
  writeMeasured(sample(), path);
  mutate(path, "f['probe_velocities/mean_speed'][1] = np.nan");
  EXPECT_HAS(refusal([&] { readMeasured(path); }),
             path + ": /probe_velocities/mean_speed[1]: value NaN: not a number");
  writeMeasured(sample(), path);
  mutate(path, "f['probe_velocities/uncertainty'][0] = -0.01");
  EXPECT_HAS(refusal([&] { readMeasured(path); }),
             path + ": /probe_velocities/uncertainty[0]: value -0.01 m/s: negative uncertainty");
  writeMeasured(sample(), path);
  mutate(path, "f['particle_series/settling/sphere1/time'][2] = 0.05");
  EXPECT_HAS(refusal([&] { readMeasured(path); }),
             path +
                 ": /particle_series/settling/sphere1/time[2]: value 0.05 s after 0.1 s: "
                 "non-monotonic time");
  writeMeasured(sample(), path);
  mutate(path, "f['displaced_counts/count'][0] = -1");
  EXPECT_HAS(refusal([&] { readMeasured(path); }),
             "/displaced_counts/count[0]: value -1: negative count");
}

TEST(MeasuredFile, RefusesMissingColumnAndShapeMismatch) {
  const auto dir = tempDir("shape");
  const auto path = dir + "/m.h5";
  writeMeasured(sample(), path);
  mutate(path, "del f['probe_velocities/position']");
  EXPECT_HAS(refusal([&] { readMeasured(path); }),
             path + ": /probe_velocities/position: missing column (required dataset not found)");
  writeMeasured(sample(), path);
  mutate(path,
         "del f['probe_velocities/mean_speed']\nd = "
         "f['probe_velocities'].create_dataset('mean_speed', data=[1.0, 2.0, "
         "3.0])\nd.attrs['unit'] = 'm/s'");
  EXPECT_HAS(refusal([&] { readMeasured(path); }),
             path + ": /probe_velocities/mean_speed: shape mismatch: [3] (expected [2])");
  writeMeasured(sample(), path);
  mutate(path,
         "del f['particle_series/settling/sphere1/velocity']\nd = "
         "f['particle_series/settling/sphere1'].create_dataset('velocity', data=np.zeros((2, "
         "3)))\nd.attrs['unit'] = 'm/s'");
  EXPECT_HAS(
      refusal([&] { readMeasured(path); }),
      "/particle_series/settling/sphere1/velocity: shape mismatch: [2, 3] (expected [3, 3])");
}

TEST(MeasuredData, WriterRefusesInvalidRecordsBeforeWriting) {
  const auto dir = tempDir("writer");
  const auto path = dir + "/m.h5";
  auto d = sample();
  d.probes[0].uncertainty = 0.0;
  EXPECT_HAS(refusal([&] { writeMeasured(d, path); }),
             "probe_velocities record 1 (case 'slope11', step 1, probe '030-080'), uncertainty: "
             "value 0 m/s: zero uncertainty");
  EXPECT_FALSE(fs::exists(path));
  d = sample();
  d.probes[1].step = 1;
  d.probes[1].probe = "030-080";
  EXPECT_HAS(refusal([&] { writeMeasured(d, path); }), "duplicate record");
  d = sample();
  d.heightDifferences[0].values.pop_back();
  EXPECT_HAS(refusal([&] { writeMeasured(d, path); }),
             "shape mismatch: 5 values for a grid of 2 x 3 points");
  d = sample();
  d.probes[1].uncertainty.reset();
  EXPECT_HAS(refusal([&] { writeMeasured(d, path); }),
             "1 of 2 records have 'uncertainty' and the others not");
  d = sample();
  d.particles[0].caseName = "a/b";
  EXPECT_HAS(refusal([&] { writeMeasured(d, path); }),
             "case name 'a/b' cannot be used as a group name");
  EXPECT_FALSE(fs::exists(path));
}

// ------------------------------------------------------------------------------ CSV import
TEST(CsvImport, ReadsEveryKindAndConvertsUnitsToSI) {
  const auto dir = tempDir("csv");
  writeText(
      dir + "/probes.csv",
      "# source: flume campaign 1\n"
      "case,step,probe,fm [m],x [m],y [m],z [m],speed [cm/s],speed_std [cm/s],uncertainty [m/s]\n"
      "slope11,1,030-080,41.0,0.30,0.80,41.0,112,11,0.027\n"
      "slope11,2,030-080,41.0,0.30,0.80,41.0,145.5,14,0.03\n");
  writeText(dir + "/heights.csv",
            "# kind: height_differences\n# spacing [mm]: 5\n# uncertainty [mm]: 2\n"
            "case,step,x [m],y [m],dz [mm]\n"
            "slope11,1,0.100,0.200,-10\n"
            "slope11,1,0.110,0.200,4\n"
            "slope11,1,0.100,0.205,1\n");
  writeText(
      dir + "/counts.csv",
      "case,step,threshold [Dn50],count,dn50 [mm]\nslope11,1,0.5,2,109\nslope11,2,0.5,7,109\n");
  writeText(dir + "/sphere.csv",
            "# case: settling\nparticle,time [ms],x [m],y [m],z [m],u [m/s],v [m/s],w "
            "[m/s],position_uncertainty [mm]\n"
            "s1,0,0,0,1.0,0,0,0,1\ns1,100,0,0,0.95,0,0,-0.6,1\ns1,200,0,0,0.87,0,0,-0.9,1\n");
  const MeasuredData d = importCsv(
      {dir + "/probes.csv", dir + "/heights.csv", dir + "/counts.csv", dir + "/sphere.csv"});
  EXPECT_EQ(d.source, "flume campaign 1");
  ASSERT_EQ(d.probes.size(), 2u);
  EXPECT_DOUBLE_EQ(*d.probes[1].meanSpeed, 1.455);
  EXPECT_DOUBLE_EQ(*d.probes[0].speedFluctuation, 0.11);
  EXPECT_FALSE(d.probes[0].meanVelocity.has_value());
  ASSERT_EQ(d.heightDifferences.size(), 1u);
  const auto& g = d.heightDifferences[0];
  EXPECT_EQ(g.nx, 3u);  // x = 0.100, 0.105 (no data), 0.110
  EXPECT_EQ(g.ny, 2u);
  EXPECT_DOUBLE_EQ(g.at(0, 0), -0.010);
  EXPECT_TRUE(std::isnan(g.at(1, 0)));
  EXPECT_DOUBLE_EQ(g.at(2, 0), 0.004);
  EXPECT_DOUBLE_EQ(g.at(0, 1), 0.001);
  EXPECT_DOUBLE_EQ(*g.uncertainty, 0.002);
  ASSERT_EQ(d.counts.size(), 2u);
  EXPECT_EQ(d.counts[1].count, 7);
  EXPECT_DOUBLE_EQ(*d.counts[1].dn50, 0.109);
  ASSERT_EQ(d.particles.size(), 1u);
  EXPECT_EQ(d.particles[0].caseName, "settling");
  EXPECT_DOUBLE_EQ(d.particles[0].time[2], 0.2);
  EXPECT_DOUBLE_EQ(*d.particles[0].positionUncertainty, 0.001);
  // And it survives the HDF5 round trip.
  writeMeasured(d, dir + "/all.h5");
  const auto r = readMeasured(dir + "/all.h5");
  EXPECT_EQ(r.probes.size(), 2u);
  EXPECT_EQ(r.heightDifferences[0].nx, 3u);
}

TEST(CsvImport, RefusesBadInputNamingFileLineColumnValueAndReason) {
  const auto dir = tempDir("csvbad");
  const std::string f = dir + "/p.csv";
  const std::string head = "case,step,probe,x [m],y [m],z [m],speed [m/s],uncertainty [m/s]\n";
  auto refuseCsv = [&](const std::string& text) {
    writeText(f, text);
    return refusal([&] { importCsv({f}); });
  };
  EXPECT_HAS(refuseCsv("case,step,probe,x [m],y [m],z [m],speed [km/h]\n"),
             f + ":1: column 'speed [km/h]': wrong unit 'km/h' (expected m/s, cm/s, mm/s)");
  EXPECT_HAS(refuseCsv(head + "A,1,030-080,0.3,0.8,1,nan,0.03\n"),
             f + ":2: column 'speed [m/s]': value 'nan': NaN");
  EXPECT_HAS(refuseCsv(head + "A,1,030-080,0.3,0.8,1,1.2,-0.03\n"),
             f + ":2 (uncertainty): value -0.03 m/s: negative uncertainty (expected > 0)");
  EXPECT_HAS(refuseCsv("case,step,probe,x [m],z [m],speed [m/s]\nA,1,p,0,0,1\n"),
             f + ":1: missing column 'y' (required for probe_velocities)");
  EXPECT_HAS(refuseCsv(head + "A,1,030-080,0.3,0.8,1,1.2\n"),
             f + ":2: 7 fields, the header (line 1) has 8 columns (shape mismatch)");
  EXPECT_HAS(refuseCsv(head + "A,1,030-080,0.3,0.8,fast,1.2,0.03\n"),
             f + ":2: column 'z [m]': value 'fast' is not a number");
  EXPECT_HAS(refuseCsv("case,step,probe,x [m],y [m],z [m],speed [m/s],depth [m]\n"),
             f + ":1: unknown column 'depth [m]'");
  EXPECT_HAS(refuseCsv(head + "A,0,030-080,0.3,0.8,1,1.2,0.03\n"),
             f + ":2: column 'step': value '0': flow step must be an integer >= 1");
  EXPECT_HAS(refuseCsv("case,step,probe,x [m],y [m],z [m],u [m/s],v [m/s]\n"),
             "missing column: the columns u, v, w go together");
  EXPECT_HAS(refuseCsv("a,b\n1,2\n"), f + ":1: cannot tell the record kind from the columns");
  EXPECT_HAS(refuseCsv("# kind: velocities\n" + head), f + ":1: kind 'velocities' is unknown");
  EXPECT_HAS(refuseCsv(head + "A,1,030-080,0.3,0.8,1,1.2,0.03\nA,1,030-080,0.3,0.8,1,1.3,0.03\n"),
             f + ":3: duplicate record: the same case, step and probe as " + f + ":2");
  // Particle series: time must increase within a series.
  EXPECT_HAS(refuseCsv("case,particle,time [s],x [m],y [m],z "
                       "[m]\nA,s,0.0,0,0,1\nA,s,0.2,0,0,1\nA,s,0.1,0,0,1\n"),
             f + ":4: column 'time [s]': value 0.1 s after 0.2 s: non-monotonic time");
  // Height differences: grid spacing stated, points on it.
  EXPECT_HAS(refuseCsv("case,step,x [m],y [m],dz [m]\nA,1,0,0,0\n"),
             f + ":1: height differences need the grid spacing");
  EXPECT_HAS(
      refuseCsv("# spacing [m]: 0.005\ncase,step,x [m],y [m],dz [m]\nA,1,0,0,0\nA,1,0.0071,0,0\n"),
      f + ":4: point (0.0071, 0) m is not on the grid of spacing 0.005 m");
  EXPECT_HAS(refuseCsv("# spacing [s]: 0.005\ncase,step,x [m],y [m],dz [m]\nA,1,0,0,0\n"),
             f + ":1: # spacing: wrong unit 's'");
  EXPECT_HAS(refusal([&] { importCsv({dir + "/missing.csv"}); }, ExitCode::Io),
             dir + "/missing.csv: cannot be opened");
}

// ------------------------------------------------------------------------------ metrics
TEST(Comparison, MetricsMatchHandValues) {
  // Residuals 0.1, -0.3, 0.2 with sigma 0.1, 0.1, 0.2:
  // bias = 0, RMSE = sqrt((0.01 + 0.09 + 0.04)/3) = sqrt(0.14/3); z = 1, -3, 1:
  // bias/sigma = -1/3, chi2 = 11, RMSE/sigma = sqrt(11/3).
  std::vector<Residual> rs{{Quantity::MeanSpeed, "a", 1.0, 1.1, 0.1, 0.1},
                           {Quantity::MeanSpeed, "b", 1.3, 1.0, -0.3, 0.1},
                           {Quantity::MeanSpeed, "c", 0.8, 1.0, 0.2, 0.2}};
  for (auto& r : rs) r.residual = r.simulated - r.measured;
  const Metrics m = metricsOf(Quantity::MeanSpeed, rs);
  EXPECT_EQ(m.n, 3u);
  EXPECT_NEAR(m.bias, 0.0, 1e-15);
  EXPECT_NEAR(m.rmse, std::sqrt(0.14 / 3), 1e-15);
  ASSERT_TRUE(m.chi2.has_value());
  EXPECT_NEAR(*m.chi2, 11.0, 1e-12);
  EXPECT_NEAR(*m.biasSigma, -1.0 / 3.0, 1e-12);
  EXPECT_NEAR(*m.rmseSigma, std::sqrt(11.0 / 3.0), 1e-12);
  EXPECT_NEAR(*m.reducedChi2, 11.0 / 3.0, 1e-12);
  // Without an uncertainty on one residual there are no sigma metrics.
  rs[2].uncertainty.reset();
  EXPECT_FALSE(metricsOf(Quantity::MeanSpeed, rs).chi2.has_value());
  EXPECT_DOUBLE_EQ(advUncertainty(1.5), std::sqrt(0.015 * 0.015 + 0.025 * 0.025));
}

TEST(Comparison, MatchesRecordsByKeyAndComparesGridsOnTheCommonLattice) {
  MeasuredData meas = sample(), sim = sample();
  sim.source = "sim";
  sim.probes[0].meanSpeed = 1.12 + 0.027;      // +1 sigma
  sim.probes[1].meanSpeed = 1.45 - 2 * 0.027;  // -2 sigma
  sim.counts[0].count = 5;                     // +2 stones
  sim.counts.pop_back();                       // one count record without a counterpart
  // The simulated grid starts one point earlier in x: measured (i, j) is simulated (i+1, j).
  auto& g = sim.heightDifferences[0];
  g.x0 = 0.095;
  g.nx = 4;
  g.values = {9.0, 0.0, -0.01, 0.5, 9.0, 0.002, 0.0, 0.03 + 0.004};
  sim.particles[0].time = {0.0, 0.2};
  sim.particles[0].position = {{0, 0, 1.0}, {0, 0, 0.85}};  // at t = 0.1: 0.925 (measured 0.95)
  sim.particles[0].velocity = {{0, 0, 0}, {0, 0, -1.0}};
  const Comparison c = compare(meas, sim);
  const Metrics* speed = c.find(Quantity::MeanSpeed);
  ASSERT_NE(speed, nullptr);
  EXPECT_EQ(speed->n, 2u);
  EXPECT_NEAR(speed->bias, -0.5 * 0.027, 1e-12);
  EXPECT_NEAR(*speed->chi2, 5.0, 1e-9);
  EXPECT_NEAR(*speed->biasSigma, -0.5, 1e-9);
  const Metrics* count = c.find(Quantity::DisplacedCount);
  ASSERT_NE(count, nullptr);
  EXPECT_EQ(count->n, 1u);
  EXPECT_DOUBLE_EQ(count->bias, 2.0);
  EXPECT_FALSE(count->chi2.has_value());  // no stated uncertainty
  ASSERT_EQ(c.unmatched.size(), 1u);
  EXPECT_HAS(c.unmatched[0], "case slope11 step 2 > 1 Dn50");
  const Metrics* h = c.find(Quantity::HeightDifference);
  ASSERT_NE(h, nullptr);
  EXPECT_EQ(h->n, 5u);  // 6 points, one NaN in the measured grid; the NaN point (2,0) maps to 0.5
  EXPECT_NEAR(h->bias, 0.004 / 5, 1e-12);
  EXPECT_NEAR(*h->chi2, 4.0, 1e-9);  // (0.004 / 0.002)^2
  const Metrics* pp = c.find(Quantity::ParticlePosition);
  ASSERT_NE(pp, nullptr);
  EXPECT_EQ(pp->n, 9u);  // 3 measured times x 3 components, all inside [0, 0.2]
  // z residuals: 0, 0.925 - 0.95 = -0.025, 0.85 - 0.87 = -0.02
  EXPECT_NEAR(pp->bias, (-0.025 - 0.02) / 9, 1e-12);
  EXPECT_NEAR(*pp->chi2, (0.025 * 0.025 + 0.02 * 0.02) / 1e-6, 1e-6);
  // With the default uncertainties the count gets sqrt(N) = sqrt(3).
  CompareOptions o;
  o.defaultUncertainties = true;
  const Comparison d = compare(meas, sim, o);
  EXPECT_NEAR(*d.find(Quantity::DisplacedCount)->chi2, 4.0 / 3.0, 1e-12);
}
