// `armorflow diagnose` on synthetic data of five tiny cases (tests/analysis/configs/,
// docs/diagnosis.md "Tests and measured figures"):
//   settle.yaml    one sphere settling in a closed box of viscous liquid, its tracked position
//                  and velocity every 2.5 ms (PTV-like noise: 0.2 mm, 2 mm/s)
//   shear.yaml     the same sphere settling next to a wall that starts moving (a shear layer)
//   channel.yaml   four spheres on the floor of a short channel, three flow steps, ten ADV probes
//                  (the flume's noise) and the spheres' tracks (1 mm, 5 mm/s)
//   profile.yaml   an open channel without stones resolved over height, 28 ADV probes (four
//                  profiles) at two inlet speeds
//   displace.yaml  four spheres rolling on a channel floor, measured as a flume campaign is:
//                  displaced counts and laser scans (height differences, 1 cm, 2 mm noise)
// For every catalogue effect, data are made with `synth` at a seeded random magnitude (or, for a
// choice, a seeded random choice) that the diagnosis is not told; the diagnosis starts from the
// baseline and must name the cause, recover the magnitude within 3 of its stated uncertainties
// (and that uncertainty must be small), and gain on held-out records. Noise-only data must give
// "no significant deficiency"; effects outside the catalogue (gravity with a horizontal part, a
// faster inlet in one step) must not be reported as a confident cause; data that cannot tell two
// causes apart (a settling sphere timed at terminal speed only) must say "ambiguous".
//
// Which case shows which effect (docs/diagnosis.md has the table): added mass, history, wall
// correction, density, drag factor and drag law on the settling sphere; lift in the shear layer;
// rolling resistance, turbulent dispersion and the instrument biases in the channel; the
// turbulence closure and bed roughness on the profiles; density and rolling resistance again on
// the displacement records. What a case cannot show is asserted, not faked (no contact and no
// shear on the settling sphere, no stones in the profile channel).
//
// Runs are cached between the cases in build/tests/analysis/diagnose-cache/<config> (keyed by
// config and build), so each config's baseline and screening runs are made once.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <functional>
#include <fstream>
#include <iostream>
#include <random>
#include <regex>
#include <set>
#include <stdexcept>

#include "../integration/Process.hpp"
#include "armorflow/analysis/Diagnosis.hpp"
#include "armorflow/analysis/MeasuredFile.hpp"
#include "armorflow/analysis/ParameterSpace.hpp"
#include "armorflow/analysis/RunCache.hpp"
#include "armorflow/analysis/SimulatedRecords.hpp"
#include "armorflow/analysis/Synthesis.hpp"
#include "armorflow/common/Error.hpp"

using namespace armorflow;
using namespace armorflow::analysis;
namespace fs = std::filesystem;
namespace t = armorflow::testing;

namespace {

#define EXPECT_HAS(text, part) EXPECT_NE((text).find(part), std::string::npos) << "text: " << (text)

struct Case {
  std::string config;
  double positionNoise = 0, velocityNoise = 0;  // m, m/s of the particle tracks (0: no tracks)
  double scanSpacing = 0, heightNoise = 0;      // m, of the laser scans (0: no scans)
  std::optional<ScanRegion> region;             // the scanned bed
};
const Case kSettle{t::src("tests/analysis/configs/settle.yaml"), 2e-4, 2e-3, 0, 0, std::nullopt};
const Case kShear{t::src("tests/analysis/configs/shear.yaml"), 2e-4, 2e-3, 0, 0, std::nullopt};
const Case kChannel{t::src("tests/analysis/configs/channel.yaml"), 1e-3, 5e-3, 0, 0, std::nullopt};
const Case kProfile{t::src("tests/analysis/configs/profile.yaml"), 0, 0, 0, 0, std::nullopt};
const Case kDisplace{t::src("tests/analysis/configs/displace.yaml"), 0, 0, 0.01, 0.002,
                     scanRegion(0.0, 0.0, 0.4, 0.2, 0.01)};

std::string cacheDir(const Case& c) {
  return std::string(ARMORFLOW_BINARY_DIR) + "/tests/analysis/diagnose-cache/" +
         fs::path(c.config).stem().string();
}

// A magnitude uniform in [lo, hi] from a fixed seed (the test's own; the diagnosis never sees it).
double drawn(std::uint64_t seed, double lo, double hi) {
  std::mt19937_64 rng(seed);
  return std::uniform_real_distribution<double>(lo, hi)(rng);
}

struct Outcome {
  DiagnosisResult r;
  DiagnosisOptions o;
  std::string dir;
  // The chosen candidate (check r.chosen >= 0 first).
  const CandidateResult& best() const {
    return r.candidates.at(static_cast<std::size_t>(std::max(0, r.chosen)));
  }
  std::string stateOf(const std::string& name) const {
    for (const auto& c : r.candidates)
      if (c.candidate.name == name) return c.state;
    return "(no such candidate)";
  }
  // The candidate called `name` (throws, failing the test, when there is none).
  const CandidateResult& get(const std::string& name) const {
    for (const auto& c : r.candidates)
      if (c.candidate.name == name) return c;
    throw std::runtime_error("no candidate '" + name + "' in the diagnosis");
  }
  std::string summary() const {
    std::ostringstream s;
    s << r.status << ": " << r.verdict << "\n";
    for (std::size_t i = 0; i < std::min<std::size_t>(5, r.candidates.size()); ++i) {
      const auto& c = r.candidates[i];
      s << "  " << c.candidate.name << " " << c.state << " value " << c.value << " +- " << c.sigma
        << " chi2 " << c.chi2 << " held out " << c.heldOutChi2 << " fit p " << c.fitPValue
        << (c.significant ? " significant" : "") << "\n";
    }
    return s.str();
  }
};

// Synthetic data with `effect` (a catalogue candidate or a config key) at `magnitude`, on top of
// `sets`, then (after `edit`, e.g. what an experiment would not have measured) the diagnosis of
// the unchanged config against them.
Outcome diagnoseSynthetic(const Case& c, const std::string& tag, const std::string& effect,
                          std::optional<double> magnitude, std::uint64_t seed,
                          const std::vector<std::string>& sets = {},
                          const std::function<void(MeasuredData&)>& edit = {}) {
  Outcome out;
  out.dir = t::tempDir("diagnose-" + tag);
  ProcessRunner runner(t::bin("armorflow"));
  const auto base = config::Document::load(c.config);
  SynthOptions so;
  so.effectKey = effect;
  so.magnitude = magnitude;
  so.seed = seed;
  so.positionNoise = c.positionNoise;
  so.velocityNoise = c.velocityNoise;
  so.heightNoise = c.heightNoise;
  so.runDir = out.dir + "/synth-run";
  so.extract.gridSpacing = c.scanSpacing;
  so.extract.region = c.region;
  so.extract.allParticles = c.positionNoise > 0;
  MeasuredData data = synthesize(config::Document::load(c.config, sets), so, runner);
  if (edit) edit(data);
  writeMeasured(data, out.dir + "/measured.h5");
  out.o.outDir = out.dir + "/diagnosis";
  out.o.cacheDir = cacheDir(c);
  out.o.buildIdentity = buildIdentity(t::bin("armorflow"));
  out.o.measuredPath = out.dir + "/measured.h5";
  out.o.configPath = c.config;
  out.o.jobs = 2;
  fs::create_directories(out.o.outDir);
  const MeasuredData measured = readMeasured(out.o.measuredPath);
  prepareDiagnosis(base, measured, out.o);
  out.r = diagnose(base, measured, out.o, runner, nullptr);
  // For the record (docs/diagnosis.md "Measured"): what was made, what was found.
  std::cout << "[diagnosis " << tag << "] " << effect << " = "
            << (magnitude ? exactText(*magnitude) : std::string("on")) << ", " << out.r.set.size() << " records, "
            << out.r.runsMade << " runs made, " << out.r.runsReused << " reused, " << out.r.wallSeconds << " s: "
            << out.summary() << std::flush;
  return out;
}

// The checks of a found cause: name, magnitude within 3 stated uncertainties, an uncertainty
// that means something, a held-out gain confirmed by the rerun of the extended config. With
// `alias`, the case cannot always tell the effect from that candidate: "ambiguous" with both
// among the best is accepted (never a confident wrong cause), and the right one still needs the
// right magnitude.
void expectCause(const Outcome& d, const std::string& name, std::optional<double> truth,
                 double maxSigma, const std::string& alias = "") {
  ASSERT_GE(d.r.chosen, 0) << d.summary();
  const CandidateResult& best = d.best();
  const CandidateResult* c = &best;
  if (alias.empty() || d.r.status == "cause") {
    ASSERT_EQ(d.r.status, "cause") << d.summary();
    EXPECT_EQ(best.candidate.name, name) << d.summary();
  } else {
    ASSERT_EQ(d.r.status, "ambiguous") << d.summary();
    std::set<std::string> top{best.candidate.name};
    for (int k : d.r.tied) top.insert(d.r.candidates[static_cast<std::size_t>(k)].candidate.name);
    EXPECT_TRUE(top.count(name) && top.count(alias)) << d.summary();
    for (int k : d.r.tied)
      if (d.r.candidates[static_cast<std::size_t>(k)].candidate.name == name)
        c = &d.r.candidates[static_cast<std::size_t>(k)];
    EXPECT_HAS(d.r.verdict, "the data cannot tell them apart");
  }
  if (truth) {
    EXPECT_NEAR(c->value, *truth, 3 * c->sigma) << d.summary();
    EXPECT_GT(c->sigma, 0.0);
    EXPECT_LT(c->sigma, maxSigma) << d.summary();
  }
  // Held out: significantly better than the baseline, and about what the noise allows
  // (chi2 of n records: n +- 4 sqrt(2 n)).
  const double n = static_cast<double>(d.r.set.size());
  EXPECT_LT(c->heldOutChi2, d.r.chi2Base - d.r.threshold1) << d.summary();
  EXPECT_LT(c->heldOutChi2, n + 4 * std::sqrt(2 * n)) << d.summary();
  EXPECT_GE(c->fitPValue, d.o.alpha);
  // The extension (of the best) was written and, for a model option, rerun with the gain.
  EXPECT_TRUE(fs::exists(d.r.extendedConfig));
  ASSERT_TRUE(d.r.extendedOk) << d.r.extendedFailure;
  EXPECT_LT(chiSquare(d.r.set, d.r.extended), d.r.chi2Base - d.r.threshold1);
  ASSERT_FALSE(d.r.heldOutMetrics.empty());
  for (std::size_t i = 0; i < d.r.baseMetrics.size(); ++i) {
    if (d.r.baseMetrics[i].rmseSigma.value_or(0) > 1.5) {  // the quantities that were wrong improve
      EXPECT_LT(d.r.heldOutMetrics[i].rmse, d.r.baseMetrics[i].rmse)
          << quantityName(d.r.baseMetrics[i].quantity);
    }
  }
}

void expectNoDeficiency(const Outcome& d) {
  EXPECT_EQ(d.r.status, "no significant deficiency") << d.summary();
  EXPECT_EQ(d.r.chosen, -1);
  for (const auto& c : d.r.candidates)
    EXPECT_FALSE(c.significant) << c.candidate.name << "\n" << d.summary();
  EXPECT_FALSE(fs::exists(d.o.outDir + "/extended.yaml"));
}

class Diagnose : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    // Runs of earlier builds are of no use.
    ProcessRunner runner(t::bin("armorflow"));
    for (const Case* c : {&kSettle, &kShear, &kChannel, &kProfile, &kDisplace})
      RunCache(runner, cacheDir(*c), buildIdentity(t::bin("armorflow"))).prune();
  }
};

}  // namespace

// ---------------------------------------------------------------- the settling sphere

TEST_F(Diagnose, SettleNoiseOnlyHasNoSignificantDeficiency) {
  const Outcome d =
      diagnoseSynthetic(kSettle, "settle-null", "coupling.forces.drag.correction_factor", 1.0, 101);
  expectNoDeficiency(d);
  EXPECT_GE(d.r.pBase, 0.01);
  // What cannot act on a sphere falling alone in still liquid is found out, not fitted.
  EXPECT_EQ(d.stateOf("rolling_resistance"), "insensitive");  // no contact
  // No shear at the sphere but that of its own wake on 2 cm cells: even C_L = 4 moves no record
  // by half a sigma, and lift is not fitted.
  EXPECT_LT(d.get("lift").sensitivity, 0.5);
  EXPECT_EQ(d.stateOf("lift"), "screened");
  EXPECT_EQ(d.stateOf("roughness.zmin"), "not applicable");   // laminar: no wall law
  EXPECT_EQ(d.stateOf("turbulent_dispersion"), "not applicable");
  EXPECT_EQ(d.stateOf("instrument_gain"), "not applicable");  // no probe records
}

TEST_F(Diagnose, SettleAddedMass) {
  const double cm = drawn(1, 0.3, 1.2);
  const Outcome d = diagnoseSynthetic(kSettle, "settle-am", "added_mass", cm, 102);
  expectCause(d, "added_mass", cm, 0.15);
  EXPECT_EQ(d.best().candidate.cause, "coupling.forces.added_mass.coefficient");
}

TEST_F(Diagnose, SettleHistoryForce) {
  const Outcome d = diagnoseSynthetic(kSettle, "settle-history", "history", std::nullopt, 103);
  expectCause(d, "history", std::nullopt, 0);
}

TEST_F(Diagnose, SettleWallCorrection) {
  const Outcome d = diagnoseSynthetic(kSettle, "settle-wall", "wall_correction", std::nullopt, 104);
  expectCause(d, "wall_correction", std::nullopt, 0);
}

TEST_F(Diagnose, SettleStoneDensity) {
  // kg/m^3 (the flume's stones: 2300-2650). The terminal speed depends on (rho_s - rho_f) / drag
  // only; the acceleration, sampled every 2.5 ms (12 samples per relaxation time), shows the
  // inertia rho_s on its own and tells a lighter sphere from more drag.
  const double rho = drawn(2, 2250, 2400);
  const Outcome d = diagnoseSynthetic(kSettle, "settle-rho", "stone_density", rho, 105);
  expectCause(d, "stone_density", rho, 10.0);
}

TEST_F(Diagnose, SettleDragFactor) {
  // The same pair the other way round: more drag with the same inertia.
  const double f = drawn(3, 0.8, 0.9);
  const Outcome d = diagnoseSynthetic(kSettle, "settle-drag", "drag_factor", f, 106);
  expectCause(d, "drag_factor", f, 0.01);
}

TEST_F(Diagnose, SettleDragLaw) {
  // A choice: one of the laws that differ from the configured Di Felice (1994) at the sphere's
  // Re = 0-3 and porosity 0.93-0.97, drawn from a seed. (Wen-Yu, Gidaspow and Huilin-Gidaspow
  // are one law above porosity 0.8: with one of them hidden the answer is "ambiguous" between
  // them, docs/diagnosis.md.)
  const std::vector<std::string> laws{"stokes", "schiller_naumann", "ergun"};
  const auto law = laws[static_cast<std::size_t>(drawn(11, 0, 3)) % laws.size()];
  const Outcome d = diagnoseSynthetic(kSettle, "settle-law", "drag_law=" + law, std::nullopt, 108);
  expectCause(d, "drag_law=" + law, std::nullopt, 0);
  EXPECT_EQ(d.best().candidate.cause, "coupling.forces.drag.law");
  // The fitted alternatives that change the drag by a constant do not explain it as well.
  for (const char* other : {"drag_factor", "stone_density"})
    EXPECT_GT(d.get(other).heldOutChi2, d.best().heldOutChi2 + d.o.ambiguity)
        << other << "\n" << d.summary();
}

TEST_F(Diagnose, SettleTimedAtTerminalSpeedCannotTellDensityFromDrag) {
  // What a classic settling experiment measures: the speed at four marks after the sphere has
  // reached its terminal speed (t = 0.15 ... 0.3 s), no positions. The terminal speed is set by
  // (rho_s - rho_f) / drag alone, so a lighter sphere and more drag explain these data equally
  // well: "ambiguous" is the right answer (the same data with the acceleration give "cause",
  // SettleStoneDensity), and the density among the tied candidates is still the right one.
  const double rho = drawn(12, 2250, 2400);
  auto terminalOnly = [](MeasuredData& m) {
    for (auto& s : m.particles) {
      ParticleSeries kept = s;
      kept.time.clear();
      kept.position.clear();
      kept.velocity.clear();
      for (std::size_t i = 0; i < s.time.size(); ++i)
        for (double mark : {0.15, 0.2, 0.25, 0.3})
          if (std::fabs(s.time[i] - mark) < 1e-6) {
            kept.time.push_back(s.time[i]);
            kept.position.push_back(s.position[i]);
            kept.velocity.push_back(s.velocity[i]);
          }
      kept.positionUncertainty.reset();  // positions not measured: not fitted
      s = kept;
    }
  };
  const Outcome d = diagnoseSynthetic(kSettle, "settle-terminal", "stone_density", rho, 109, {},
                                      terminalOnly);
  EXPECT_EQ(d.r.set.size(), 4u * 3u + 3u);  // four speeds (3 components), three counts
  ASSERT_EQ(d.r.status, "ambiguous") << d.summary();
  expectCause(d, "stone_density", rho, 40.0, "drag_factor");
}

TEST_F(Diagnose, SettleHorizontalGravityIsNotACatalogueCause) {
  // Outside the catalogue: gravity with a horizontal part drives the sphere sideways, which no
  // candidate does in the symmetric box.
  const double gx = drawn(4, 0.3, 0.6);  // m/s^2
  std::ostringstream g;
  g << "gravity=[" << gx << ", 0, -9.81]";
  const Outcome d = diagnoseSynthetic(
      kSettle, "settle-gx", "coupling.forces.drag.correction_factor", 1.0, 107, {g.str()});
  EXPECT_EQ(d.r.status, "unexplained residual") << d.summary();
  EXPECT_EQ(d.r.chosen, -1);
  EXPECT_LT(d.r.pBase, 0.01);
  // The residual pattern says where: the particle positions.
  std::string pattern;
  for (const auto& l : d.r.basePattern.lines) pattern += l + "\n";
  EXPECT_HAS(pattern, "particle_position");
  EXPECT_HAS(pattern, "large: case settle particle 0 t = ");
}

// ---------------------------------------------------------------- the channel

TEST_F(Diagnose, ChannelNoiseOnlyHasNoSignificantDeficiency) {
  const Outcome d = diagnoseSynthetic(kChannel, "channel-null",
                                      "coupling.forces.drag.correction_factor", 1.0, 201);
  expectNoDeficiency(d);
  // Probes, counts and tracks: about 500 records, cross-validated in 10 folds.
  EXPECT_GT(d.r.set.size(), 300u);
  EXPECT_EQ(d.r.set.folds, 10);
  EXPECT_EQ(d.stateOf("instrument_gain"), "evaluated");  // scored without a run
  EXPECT_EQ(d.stateOf("roughness.zmin"), "screened");    // below the fit threshold: not fitted
}

TEST_F(Diagnose, ChannelInstrumentGain) {
  const double b = drawn(5, 0.1, 0.25);
  const Outcome d = diagnoseSynthetic(kChannel, "channel-gain", "instrument_gain", b, 202);
  expectCause(d, "instrument_gain", b, 0.03);
  EXPECT_EQ(d.best().runs, 0);              // fitted without any run
  EXPECT_TRUE(d.r.extendedRunDir.empty());  // nothing to rerun: the model is unchanged
  EXPECT_HAS(t::readFile(d.r.extendedConfig), "# a non-physical cause: the model is unchanged");
}

TEST_F(Diagnose, ChannelInstrumentOffset) {
  const double b = drawn(6, 0.05, 0.1);  // m/s
  const Outcome d = diagnoseSynthetic(kChannel, "channel-offset", "instrument_offset", b, 203);
  expectCause(d, "instrument_offset", b, 0.015);
}

TEST_F(Diagnose, ChannelRollingResistance) {
  const double mu = drawn(7, 0.03, 0.08);  // the spheres roll on the floor in the second step
  const Outcome d = diagnoseSynthetic(kChannel, "channel-roll", "rolling_resistance", mu, 204);
  expectCause(d, "rolling_resistance", mu, 0.01);
}

TEST_F(Diagnose, ChannelTurbulentDispersion) {
  const double tl = drawn(8, 0.06, 0.15);  // s
  const Outcome d = diagnoseSynthetic(kChannel, "channel-disp", "turbulent_dispersion", tl, 205);
  expectCause(d, "turbulent_dispersion", tl, 0.03);
}

TEST_F(Diagnose, ChannelBedRoughness) {
  // m, 1-2 sphere diameters. The rough bed slows the flow at the spheres, which moves them as
  // added mass or other drag would, and the ten probes on 5 cm cells hardly see it (26 probes
  // over the height of this channel change by chi2 = 12 in all for ks = 0.05 m, measured): the
  // channel cannot always tell, "ambiguous" with added mass is accepted here. The profile case
  // resolves the flow over height and names it (ProfileBedRoughness).
  const double ks = drawn(9, 0.04, 0.07);
  const Outcome d = diagnoseSynthetic(kChannel, "channel-rough", "roughness.zmin", ks, 206);
  expectCause(d, "roughness.zmin", ks, 0.02, "added_mass");
}

TEST_F(Diagnose, ChannelFasterInletInOneStepIsNotACatalogueCause) {
  // Outside the catalogue: the last step's inlet 10-15 % faster. The spheres' tracks can be
  // fitted by more drag, but the probes of that step stay wrong.
  const double u = 0.6 * drawn(10, 1.1, 1.15);
  const Outcome d = diagnoseSynthetic(kChannel, "channel-inlet", "flow.steps[2].velocity", u, 207);
  EXPECT_NE(d.r.status, "cause") << d.summary();
  EXPECT_EQ(d.r.status, "unexplained residual") << d.summary();
  std::string pattern;
  for (const auto& l : d.r.basePattern.lines) pattern += l + "\n";
  EXPECT_HAS(pattern, "by flow step (mean residual / sigma): step 1 ");
}

// ---------------------------------------------------------------- the shear layer

TEST_F(Diagnose, ShearNoiseOnlyHasNoSignificantDeficiency) {
  const Outcome d =
      diagnoseSynthetic(kShear, "shear-null", "coupling.forces.drag.correction_factor", 1.0, 401);
  expectNoDeficiency(d);
}

TEST_F(Diagnose, ShearLift) {
  // C_L around the law's 1: the lift moves the sphere across the fall (x), which no other
  // candidate does.
  const double cl = drawn(13, 0.5, 2.0);
  const Outcome d = diagnoseSynthetic(kShear, "shear-lift", "lift", cl, 402);
  expectCause(d, "lift", cl, 0.1);
  EXPECT_EQ(d.best().candidate.cause, "coupling.forces.lift.coefficient");
}

// ---------------------------------------------------------------- the profiles

TEST_F(Diagnose, ProfileNoiseOnlyHasNoSignificantDeficiency) {
  // No stones: what acts on stones cannot act here, and says so.
  const Outcome d = diagnoseSynthetic(kProfile, "profile-null", "instrument_gain", 0.0, 301);
  expectNoDeficiency(d);
  EXPECT_EQ(d.r.set.size(), 2u * 28u);  // 28 probes, two flow steps
  for (const char* name : {"drag_factor", "lift", "added_mass", "stone_density", "history"}) {
    EXPECT_EQ(d.stateOf(name), "not applicable") << name;
    EXPECT_HAS(d.get(name).note, "acts on stones and the config has none");
  }
}

TEST_F(Diagnose, ProfileTurbulenceClosure) {
  // A choice: the data come from the k-epsilon closure, the model uses mixing length. The other
  // alternative (laminar) and the causes that also act on every probe (bed roughness, an
  // instrument gain or offset) must not explain the profiles as well.
  const Outcome d =
      diagnoseSynthetic(kProfile, "profile-keps", "turbulence=k-epsilon", std::nullopt, 302);
  expectCause(d, "turbulence=k-epsilon", std::nullopt, 0);
  EXPECT_EQ(d.best().candidate.cause, "cfd.turbulence.model");
  EXPECT_FALSE(d.get("turbulence=laminar").significant) << d.summary();
}

TEST_F(Diagnose, ProfileBedRoughness) {
  // m, 0.2-0.6 of the first cell (1 cm): slower near the bed, faster above at both speeds, which
  // neither a closure nor an instrument error gives. (In the tiny channel the four coarse probes
  // see a bed roughness hardly at all and the spheres cannot tell it from their own density:
  // ChannelBedRoughness.)
  const double ks = drawn(14, 0.002, 0.006);
  const Outcome d = diagnoseSynthetic(kProfile, "profile-rough", "roughness.zmin", ks, 303);
  expectCause(d, "roughness.zmin", ks, 0.001);
}

// ---------------------------------------------------------------- the displacement records

TEST_F(Diagnose, DisplaceNoiseOnlyHasNoSignificantDeficiency) {
  const Outcome d = diagnoseSynthetic(kDisplace, "displace-null", "stone_density", 2650.0, 501);
  expectNoDeficiency(d);
  // Counts (3 thresholds x 3 steps) and three whole-bed scans of 41 x 21 points.
  EXPECT_EQ(d.r.set.size(), 9u + 3u * 41u * 21u);
}

TEST_F(Diagnose, DisplaceStoneDensity) {
  // kg/m^3: lighter stones roll further. What the scans after each step show is mainly the ratio
  // of drag to submerged weight, as for the terminal speed of a settling sphere: a sphere rolling
  // without resistance under drag f D and inertia ~rho_s moves exactly as one with f/k and
  // rho_s/k. The rolling resistance mu_roll R F_n (F_n ~ rho_s - rho_f, not ~f) breaks that
  // only weakly, and the records that tell the two apart are a few grid points at the stones'
  // edges: a drag factor can come out "ambiguous" with the density (Vuong's test on few
  // informative records among 2600), which is accepted; the density must have the right value.
  // (Tracks, as in the channel, or the settling transient show the inertia itself.)
  const double rho = drawn(15, 2300, 2500);
  const Outcome d = diagnoseSynthetic(kDisplace, "displace-rho", "stone_density", rho, 502);
  expectCause(d, "stone_density", rho, 10.0, "drag_factor");
}

TEST_F(Diagnose, DisplaceRollingResistance) {
  // mu_roll above the configured 0.05: the spheres hardly move in the first step and roll less
  // in the others.
  const double mu = drawn(16, 0.06, 0.09);
  const Outcome d = diagnoseSynthetic(kDisplace, "displace-roll", "rolling_resistance", mu, 503);
  expectCause(d, "rolling_resistance", mu, 0.005);
}

// ---------------------------------------------------------------- the commands

TEST_F(Diagnose, CommandsSynthAndDiagnoseWriteTheReports) {
  const std::string dir = t::tempDir("diagnose-cli");
  const std::string measured = dir + "/am.h5", out = dir + "/diag";
  const std::string cm = "0.7";
  auto r = t::run({t::bin("armorflow"), "synth", kSettle.config, "--effect", "added_mass",
                   "--magnitude", cm, "--seed", "108", "--out", measured, "--particles", "--grid",
                   "0", "--position-noise", "2e-4", "--velocity-noise", "2e-3"},
                  dir);
  ASSERT_EQ(r.code, 0) << r.out << r.err;
  EXPECT_HAS(r.out, "synthetic data with added_mass = 0.7");
  r = t::run({t::bin("armorflow"), "diagnose", kSettle.config, "--measured", measured, "--out", out,
              "--jobs", "2", "--cache", cacheDir(kSettle)},
             dir);
  ASSERT_EQ(r.code, 0) << r.out << r.err;
  EXPECT_HAS(r.out, "baseline: chi2 ");
  EXPECT_HAS(r.out, "cause: Cause: added_mass (coupling.forces.added_mass.coefficient) = ");
  // report.json: machine-readable verdict, magnitude, uncertainty, gain, ranked candidates.
  const std::string json = t::readFile(out + "/report.json");
  EXPECT_HAS(json, "\"format\": \"armorflow-diagnosis\"");
  EXPECT_HAS(json, "\"status\": \"cause\"");
  EXPECT_HAS(json, "\"cause\": \"coupling.forces.added_mass.coefficient\"");
  EXPECT_HAS(json, "\"rmse_held_out_after\"");
  EXPECT_HAS(json, "\"rank\": 1, \"name\": \"added_mass\"");
  std::smatch m;
  ASSERT_TRUE(std::regex_search(
      json, m, std::regex("\"magnitude\": ([-0-9.eE+]+),\n  \"uncertainty\": ([-0-9.eE+]+)")));
  EXPECT_NEAR(std::stod(m[1]), 0.7, 3 * std::stod(m[2]));
  // The checked python reads it back as JSON and the plots exist.
  std::ofstream(dir + "/check.py") << R"(import json, sys, os
r = json.load(open(sys.argv[1] + '/report.json'))
assert r['status'] == 'cause' and r['candidate'] == 'added_mass', r['status']
assert r['gain']['chi2_held_out_after'] < r['gain']['chi2_before']
assert r['gain']['per_quantity']['particle_velocity']['rmse_held_out_after'] < r['gain']['per_quantity']['particle_velocity']['rmse_before']
names = [c['name'] for c in r['candidates']]
assert names[0] == 'added_mass' and len(names) == len(set(names))
for p in ('measured_vs_simulated', 'residuals_vs_position', 'residuals_vs_height', 'residuals_vs_velocity', 'residuals_vs_time'):
    f = sys.argv[1] + '/plots/' + p + '.png'
    assert os.path.getsize(f) > 1000, f
    assert open(f, 'rb').read(8) == b'\x89PNG\r\n\x1a\n', f
print('ok')
)";
  const auto c = t::run({"/usr/bin/python3", dir + "/check.py", out}, dir);
  EXPECT_EQ(c.code, 0) << c.out << c.err;
  EXPECT_HAS(c.out, "ok");
  const std::string md = t::readFile(out + "/report.md");
  EXPECT_HAS(md, "## Verdict: cause");
  EXPECT_HAS(md, "![residuals_vs_time.png](plots/residuals_vs_time.png)");
  EXPECT_HAS(md, "| 1 | `added_mass` | fitted | 1 | ");
  const std::string ext = t::readFile(out + "/extended.yaml");
  EXPECT_HAS(ext, "coefficient: ");
  EXPECT_TRUE(fs::exists(out + "/extended/results.h5"));
  EXPECT_HAS(t::readFile(out + "/residuals.csv"),
             "quantity,unit,record,group,fold,step,location,x,y,z,height");
}

TEST_F(Diagnose, BadInputIsRefusedBeforeAnyRun) {
  const std::string dir = t::tempDir("diagnose-bad");
  const std::string out = dir + "/diag";
  // A measured file for the channel.
  MeasuredData m;
  ProbeVelocity p;
  p.caseName = "channel";
  p.step = 1;
  p.probe = "B005-005";
  p.position = {0.3, 0.05, 0.05};
  p.meanSpeed = 0.3;
  p.uncertainty = 0.026;
  m.probes.push_back(p);
  m.source = "test";
  writeMeasured(m, dir + "/m.h5");
  auto diagnoseWith = [&](const std::vector<std::string>& extra) {
    std::vector<std::string> argv{t::bin("armorflow"),
                                  "diagnose",
                                  kChannel.config,
                                  "--measured",
                                  dir + "/m.h5",
                                  "--out",
                                  out};
    argv.insert(argv.end(), extra.begin(), extra.end());
    return t::run(argv, dir);
  };
  auto r = diagnoseWith({"--candidates", "added_mas"});
  EXPECT_EQ(r.code, 1);
  EXPECT_HAS(r.err, "diagnose: unknown candidate 'added_mas' for " + kChannel.config +
                        " (candidates: drag_factor, ");
  r = diagnoseWith({"--alpha", "1.5"});
  EXPECT_EQ(r.code, 1);
  EXPECT_HAS(r.err, "diagnose: --alpha must be in (0, 1)");
  r = diagnoseWith({"--fit", "displaced_count"});
  EXPECT_EQ(r.code, 2);
  EXPECT_HAS(r.err, "case 'channel' has no displaced_count records to fit");
  m.probes[0].probe = "999-999";
  writeMeasured(m, dir + "/m.h5");
  r = diagnoseWith({});
  EXPECT_EQ(r.code, 2);
  EXPECT_HAS(r.err,
             "probe '999-999' (case 'channel', step 1) is not a probe of " + kChannel.config);
  r = t::run({t::bin("armorflow"), "diagnose", kChannel.config, "--out", out}, dir);
  EXPECT_EQ(r.code, 1);
  EXPECT_HAS(r.err, "diagnose: CONFIG, --measured FILE and --out DIR are required (or --list)");
  EXPECT_FALSE(fs::exists(out + "/runs")) << "no run may start";
  // synth: a switch takes no magnitude, a parameter needs one within its bounds, names are checked.
  r = t::run({t::bin("armorflow"), "synth", kChannel.config, "--effect", "history", "--magnitude",
              "1", "--seed", "1", "--out", dir + "/s.h5"},
             dir);
  EXPECT_EQ(r.code, 1);
  EXPECT_HAS(r.err, "synth: --effect history is a switch without a parameter; omit --magnitude");
  r = t::run({t::bin("armorflow"), "synth", kChannel.config, "--effect", "added_mass",
              "--magnitude", "3", "--seed", "1", "--out", dir + "/s.h5"},
             dir);
  EXPECT_EQ(r.code, 2);
  EXPECT_HAS(r.err,
             "synth: --effect added_mass --magnitude 3: outside [0, 2] - "
             "(coupling.forces.added_mass.coefficient)");
  r = t::run({t::bin("armorflow"), "synth", kChannel.config, "--effect", "added_mas", "--magnitude",
              "0.5", "--seed", "1", "--out", dir + "/s.h5"},
             dir);
  EXPECT_EQ(r.code, 2);
  EXPECT_HAS(r.err,
             "synth: --effect 'added_mas' is neither a config key nor a candidate of the diagnosis "
             "catalogue");
  r = t::run({t::bin("armorflow"), "synth", kSettle.config, "--effect", "roughness.zmin",
              "--magnitude", "0.01", "--seed", "1", "--out", dir + "/s.h5"},
             dir);
  EXPECT_EQ(r.code, 2);
  EXPECT_HAS(r.err, "synth: --effect roughness.zmin cannot act in " + kSettle.config +
                        ": wall functions act only with a turbulence closure");
  EXPECT_FALSE(fs::exists(dir + "/s.h5"));
  // The catalogue is listed.
  r = t::run({t::bin("armorflow"), "diagnose", "--list"}, dir);
  EXPECT_EQ(r.code, 0);
  EXPECT_HAS(r.out,
             "| `rolling_resistance` | dem.contact.rolling_resistance, dem.contact.stone.mu_roll");
}
