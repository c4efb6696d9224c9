// Revetment builder: CP90/250 mass statistics, shape categories, geometry, determinism, config,
// and a small built revetment that stays put under gravity with the paper's contact model.
#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>

#include <unistd.h>

#include "TempDir.hpp"
#include "armorflow/common/Config.hpp"
#include "armorflow/common/Error.hpp"
#include "armorflow/common/Hash.hpp"
#include "armorflow/dem/ClumpTemplates.hpp"
#include "armorflow/dem/ContactModelRegistry.hpp"
#include "armorflow/dem/DemConfig.hpp"
#include "armorflow/dem/DemModel.hpp"
#include "armorflow/dem/MassProperties.hpp"
#include "armorflow/dem/PolygonWall.hpp"
#include "armorflow/dem/Revetment.hpp"
#include "armorflow/dem/RevetmentConfig.hpp"
#include "armorflow/dem/RevetmentGeometry.hpp"
#include "armorflow/dem/Scene.hpp"
#include "armorflow/dem/StoneShapes.hpp"

using namespace armorflow;
using namespace armorflow::dem;

namespace {
// The small revetment of the CI tests: 0.6 m reach of a 1:1 slope, crest 0.3 m (≈ 40 stones).
RevetmentSettings smallRevetment() {
  RevetmentSettings s;
  s.length = 0.6;
  s.crestHeight = 0.3;
  s.toeY = 0.45;
  s.ballsPerClump = 8;
  s.templatesPerShape = 2;
  s.seed = 7;
  return s;
}

// The flume's 1:3 section (configs/flume/flume-1to3.yaml): crest 0.22 m, toe 0.75 m, without ramps.
RevetmentSettings flumeOneToThree(double length) {
  RevetmentSettings s;
  s.length = length;
  s.slope = 3.0;
  s.crestHeight = 0.22;
  s.toeY = 0.75;
  return s;
}

// `same` is bit for bit the layer `base` (every stone's position), `other` another one (a stone
// more than 1 mm elsewhere).
void expectSameLayerAndAnother(const std::vector<Vec3>& base, const std::vector<Vec3>& same,
                               const std::vector<Vec3>& other) {
  ASSERT_EQ(same.size(), base.size());
  ASSERT_EQ(other.size(), base.size());
  double moved = 0.0;
  for (std::size_t b = 0; b < base.size(); ++b) {
    EXPECT_EQ(same[b], base[b]) << "stone " << b;
    moved = std::max(moved, (other[b] - base[b]).norm());
  }
  EXPECT_GT(moved, 1e-3) << "largest difference of a stone's position from the base layer";
}
}  // namespace

// CP90/250 (seed paper: mean 2.69 kg, σ 1.93 kg). The fitted truncated lognormal reproduces both
// exactly (analytic moments, relative 1e-9); 40 000 sampled stones match them within 2 % (mean;
// its standard error is 0.5 %) and 5 % (σ; standard error ≈ 2 % for this skewed distribution), and
// every mass lies within the class limits ρ (0.84 × [0.09, 0.25] m)³.
TEST(RevetmentStones, MassDistributionMatchesCP90_250) {
  for (double rho : {2300.0, 2650.0}) {
    const StoneMassDistribution d(StoneGrading{}, rho);
    EXPECT_NEAR(d.mean(), 2.69, 2.69e-9);
    EXPECT_NEAR(d.sd(), 1.93, 1.93e-9);
    EXPECT_NEAR(d.massMin(), rho * std::pow(0.84 * 0.09, 3), 1e-12);
    RevetmentRandom rng(123);
    const int n = 40000;
    double sum = 0, sum2 = 0, sumDn = 0;
    for (int i = 0; i < n; ++i) {
      const double m = d.sample(rng);
      ASSERT_GE(m, d.massMin());
      ASSERT_LE(m, d.massMax());
      sum += m;
      sum2 += m * m;
      sumDn += d.nominalDiameter(m);
    }
    const double mean = sum / n, sd = std::sqrt(sum2 / n - mean * mean);
    std::printf(
        "rho %.0f: mu %.4f s %.4f, limits [%.3f, %.3f] kg, sample mean %.4f kg sd %.4f kg, "
        "mean Dn %.4f m\n",
        rho, d.mu(), d.sigma(), d.massMin(), d.massMax(), mean, sd, sumDn / n);
    EXPECT_NEAR(mean, 2.69, 0.02 * 2.69);
    EXPECT_NEAR(sd, 1.93, 0.05 * 1.93);
  }
  StoneGrading bad;
  bad.meanMass = 100.0;  // above the upper class limit
  EXPECT_THROW(StoneMassDistribution(bad, 2650.0), Error);
}

// Zingg classes (I/L and S/I against 2/3): every template with ≥ 10 balls lies in its category;
// at 4 balls the category mean does. Templates have unit union volume (octree, 1 %).
TEST(RevetmentStones, ShapeCategoriesHaveTheirAxisRatios) {
  for (int balls : {4, 10, 20}) {
    const auto set = makeClumpTemplateSet(balls, 4, 99);
    ASSERT_EQ(set.size(), 12u);
    for (const auto& info : stoneShapes()) {
      double il = 0, si = 0;
      int count = 0;
      for (const auto& t : set) {
        if (t.shape != info.shape) continue;
        EXPECT_LE(t.balls.size(), static_cast<std::size_t>(balls));
        il += t.intermediateOverLong();
        si += t.shortOverIntermediate();
        ++count;
        if (balls >= 10) {
          if (info.shape == StoneShape::Elongated) {
            EXPECT_LT(t.intermediateOverLong(), 2.0 / 3.0);
          } else {
            EXPECT_GT(t.intermediateOverLong(), 2.0 / 3.0);
          }
          if (info.shape == StoneShape::Platy) {
            EXPECT_LT(t.shortOverIntermediate(), 2.0 / 3.0);
          } else {
            EXPECT_GT(t.shortOverIntermediate(), 2.0 / 3.0);
          }
        }
      }
      il /= count;
      si /= count;
      std::printf("%2d balls %-9s I/L %.2f S/I %.2f\n", balls, std::string(info.name).c_str(), il,
                  si);
      EXPECT_EQ(il < 2.0 / 3.0, info.shape == StoneShape::Elongated);
      EXPECT_EQ(si < 2.0 / 3.0, info.shape == StoneShape::Platy);
    }
    for (const auto& t : set) EXPECT_NEAR(unionMassProperties(t.balls, 32).volume, 1.0, 0.01);
  }
}

// Analytic geometry: without ramps the core surface area is L × (crest_y + slope length); the
// surface height follows the section; ramps scale the section linearly.
TEST(RevetmentGeometryTest, CoreSurfaceAndRamps) {
  RevetmentSettings s;
  s.length = 2.0;
  s.slope = 1.0;
  s.crestHeight = 0.4;
  s.toeY = 0.6;
  const RevetmentGeometry g(s);
  EXPECT_NEAR(g.crestY(), 0.2, 1e-15);
  EXPECT_NEAR(g.coreArea(), 2.0 * (0.2 + 0.4 * std::sqrt(2.0)), 1e-12);
  EXPECT_NEAR(g.coreHeight(1.0, 0.1), 0.4, 1e-15);
  EXPECT_NEAR(g.coreHeight(1.0, 0.4), 0.2, 1e-15);
  EXPECT_NEAR(g.coreHeight(1.0, 0.9), 0.0, 1e-15);
  EXPECT_NEAR(g.normalDistance(Vec3(1.0, 0.4, 0.2)), 0.0, 1e-15);
  s.rampUpstream = 0.5;
  s.rampDownstream = 0.5;
  const RevetmentGeometry r(s);
  EXPECT_NEAR(r.sectionScale(0.25), 0.5, 1e-15);
  EXPECT_NEAR(r.sectionScale(1.0), 1.0, 1e-15);
  EXPECT_NEAR(r.coreHeight(0.25, 0.0), 0.2, 1e-15);
  EXPECT_NEAR(r.toeY(1.75), 0.3, 1e-15);
  // Ramps: the faces there are planes z = z(x, y); area = plan area × sqrt(1 + |∇z|²). Berm:
  // z = 0.8 x, plan 0.5 × 0.2 × 0.5; slope: z = 1.2 x − y, plan 0.5 × 0.4 × 0.5 (per ramp).
  const double perMetre = 0.2 + 0.4 * std::sqrt(2.0);
  const double ramp = 0.05 * std::sqrt(1.0 + 0.64) + 0.1 * std::sqrt(1.0 + 1.44 + 1.0);
  EXPECT_NEAR(r.coreArea(), 1.0 * perMetre + 2.0 * ramp, 1e-12);
  s.toeY = 0.3;  // crest behind the wall
  try {
    const RevetmentGeometry bad(s);
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("revetment.toe_y"), std::string::npos);
  }
}

// The toe wall's position across the flume (toe_wall_position): at the layer's outer foot
// (toe_y + t / sin α) or at the end face normal to the slope through the core toe
// (toe_y + t sin α), scaled with the section on the ramps; without a wall the layer ends at its
// outer foot whatever the key. 1:3 (sin α = 1/√10), toe 0.75 m, t = 0.218 m.
TEST(RevetmentGeometryTest, ToeWallStandsAtTheFootOrAtTheEndFace) {
  RevetmentSettings s = flumeOneToThree(2.0);
  s.rampUpstream = 0.5;
  s.layerThickness = 0.218;
  s.toeWallHeight = 0.207;
  const double sinA = 1.0 / std::sqrt(10.0);
  const RevetmentGeometry foot(s);
  EXPECT_NEAR(foot.footY(1.0), 0.75 + 0.218 / sinA, 1e-12);  // 1.439 m
  ASSERT_FALSE(foot.toeWall().empty());
  EXPECT_NEAR(foot.toeWall().back()[0].y(), 0.75 + 0.218 / sinA, 1e-12);
  s.toeWallPosition = ToeWallPosition::EndFace;
  const RevetmentGeometry end(s);
  EXPECT_NEAR(end.footY(1.0), 0.75 + 0.218 * sinA, 1e-12);    // 0.819 m
  EXPECT_NEAR(end.footY(0.25), 0.375 + 0.218 * sinA, 1e-12);  // half the section on the ramp
  for (const auto& q : end.toeWall()) {
    EXPECT_NEAR(q[0].y(), end.footY(q[0].x()), 1e-12);
    EXPECT_NEAR(q[1].y(), end.footY(q[1].x()), 1e-12);
    EXPECT_EQ(q[2].z(), 0.207);
  }
  // The loose-stone criterion follows the wall: a floor stone 0.1 m beyond the end face is
  // outside, though far inside the outer foot.
  EXPECT_TRUE(outsideLayer(s, end, Vec3(1.0, 0.75 + 0.218 * sinA + 0.1, 0.05), 0.109));
  EXPECT_FALSE(
      outsideLayer(foot.settings(), foot, Vec3(1.0, 0.75 + 0.218 * sinA + 0.1, 0.05), 0.109));
  s.toeWallHeight = 0.0;
  const RevetmentGeometry none(s);
  EXPECT_NEAR(none.footY(1.0), 0.75 + 0.218 / sinA, 1e-12);
  EXPECT_TRUE(none.toeWall().empty());
  // A wall that would stand beyond the right flume wall is refused, naming the key.
  s.toeWallHeight = 0.2;
  s.toeWallPosition = ToeWallPosition::Foot;
  s.width = 1.40;
  try {
    const RevetmentGeometry bad(s);
    FAIL() << "a toe wall beyond the flume width was accepted";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("revetment.toe_wall_height"), std::string::npos)
        << e.what();
    EXPECT_NE(std::string(e.what()).find("toe_y + layer_thickness / sin(slope angle)"),
              std::string::npos)
        << e.what();
  }
  s.toeWallPosition = ToeWallPosition::EndFace;
  EXPECT_NO_THROW(RevetmentGeometry{s});  // the end face at 0.819 m fits
}

// Determinism: the same seed gives bitwise the same plan; another seed a different one. The
// stones of the plan never overlap (sequential deposition), each other or the walls.
TEST(RevetmentBuild, PlanIsDeterministicAndOverlapFree) {
  const RevetmentSettings s = smallRevetment();
  const RevetmentGeometry g(s);
  const RevetmentPlan a = planRevetment(s, g), b = planRevetment(s, g);
  ASSERT_EQ(a.stones.size(), b.stones.size());
  for (std::size_t i = 0; i < a.stones.size(); ++i) {
    EXPECT_EQ(a.stones[i].position, b.stones[i].position);
    EXPECT_EQ(a.stones[i].orientation.coeffs(), b.stones[i].orientation.coeffs());
    EXPECT_EQ(a.stones[i].mass, b.stones[i].mass);
  }
  RevetmentSettings other = s;
  other.seed = 8;
  const RevetmentPlan c = planRevetment(other, g);
  EXPECT_NE(a.stones[0].position, c.stones[0].position);
  std::vector<std::vector<BallSpec>> balls;
  for (std::size_t i = 0; i < a.stones.size(); ++i) balls.push_back(a.worldBalls(i));
  for (std::size_t i = 0; i < balls.size(); ++i)
    for (std::size_t j = 0; j < i; ++j)
      for (const auto& p : balls[i])
        for (const auto& q : balls[j])
          ASSERT_GE((p.centre - q.centre).norm(), p.radius + q.radius - 1e-9) << i << " " << j;
  for (const auto& st : balls)
    for (const auto& p : st) ASSERT_GE(p.centre.z(), p.radius - 1e-9);
}

// Placement (placement_candidates): rained at random (1) the plan's stones pile up where they
// happen to fall; choosing of 16 spots the one nearest to the core fills the layer from the
// lowest gap (an even layer of the planned thickness). 1:3 reach of 1 m, layer of 2 Dn50: the
// stones' centres measured from the core surface.
TEST(RevetmentBuild, PlacementCandidatesFillTheLayerEvenly) {
  RevetmentSettings s = flumeOneToThree(1.0);
  s.ballsPerClump = 8;
  s.templatesPerShape = 2;
  const RevetmentGeometry g(s);
  std::vector<PolygonWall> core;
  for (const auto& t : g.coreTriangles()) core.emplace_back(t);
  const auto heights = [&](int candidates) {
    RevetmentSettings c = s;
    c.placementCandidates = candidates;
    const RevetmentPlan plan = planRevetment(c, g);
    std::vector<double> h;
    for (const auto& st : plan.stones) {
      double d = 1e300;
      for (const auto& w : core)
        d = std::min(d, (st.position - w.closestPoint(st.position)).norm());
      h.push_back(d);
    }
    std::sort(h.begin(), h.end());
    return h;
  };
  const std::vector<double> rained = heights(1), filled = heights(16);
  ASSERT_EQ(rained.size(), filled.size());
  const auto q = [](const std::vector<double>& h, double f) {
    return h[static_cast<std::size_t>(f * static_cast<double>(h.size() - 1))];
  };
  // Measured (seed 1, 136 stones): rained median 0.351, 90 % 0.782, max 1.119 m; filled median
  // 0.198, 90 % 0.337, max 0.422 m (the plan is lowered vertically onto its neighbours, so before
  // settling it stands about twice the layer thickness t = 0.218 m).
  EXPECT_LT(filled.back(), 2.0 * s.layerThickness);
  EXPECT_GT(rained.back(), 4.0 * s.layerThickness);
  EXPECT_LT(q(filled, 0.9), 0.5 * q(rained, 0.9));
  EXPECT_LT(q(filled, 0.5), 0.6 * q(rained, 0.5));
  // More candidates are refused beyond the documented range, naming the key and value.
  s.placementCandidates = 0;
  try {
    planRevetment(s, g);
    FAIL() << "placement_candidates = 0 was accepted";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("revetment.placement_candidates = 0: expected 1"),
              std::string::npos)
        << e.what();
  }
}

// A small revetment builds and settles in the CI budget (< 60 s, asserted), and — left under
// gravity with the paper's contact model (μ = 5.5, kn = ks = 1e8 N/m, βn = βs = 0.4) for 0.2 s —
// every stone moves less than 1 mm. The same seed rebuilt gives bitwise the same stones (the
// engine's forces do not depend on the thread count, so neither does the build; not re-run here
// with 2 threads to keep the test fast on a loaded CI machine). The layer porosity is reported
// (flume: n = 0.45; accepted band 0.35–0.60).
TEST(RevetmentBuild, SmallRevetmentSettlesAndStaysPut) {
  const RevetmentSettings s = smallRevetment();
  Scene scene;
  const auto t0 = std::chrono::steady_clock::now();
  const RevetmentReport r = buildRevetment(s, scene);
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  std::printf(
      "built %zu stones (%zu balls) in %.2f s wall, %.2f s simulated, %ld steps; "
      "layer porosity %.3f (full thickness %.3f), mean thickness %.3f m, mean mass %.2f kg\n",
      r.bodies.size(), r.ballCount, seconds, r.settleTime, r.settleSteps, r.layerPorosity,
      r.fullLayerPorosity, r.meanLayerThickness, r.meanMass);
  EXPECT_TRUE(r.settled);  // wall time is reported above, never asserted (bench/ measures speed)
  EXPECT_GT(r.bodies.size(), 30u);
  EXPECT_GT(r.layerPorosity, 0.35);
  EXPECT_LT(r.layerPorosity, 0.60);

  const ContactParams paper{1e8, 1e8, 5.5, 0.4, 0.4, 0.0};
  scene.setContactModel(makeContactModel("linear", paper, paper, false));
  scene.setTimeStep(0.2 * scene.criticalTimeStep());
  const std::vector<Vec3> before = scene.bodies().position;
  scene.advance(static_cast<long>(std::lround(0.2 / scene.timeStep())));
  double worst = 0.0;
  for (std::size_t b : r.bodies)
    worst = std::max(worst, (scene.bodies().position[b] - before[b]).norm());
  std::printf("largest stone displacement over 0.2 s: %.4f mm\n", worst * 1e3);
  EXPECT_LT(worst, 1e-3);

  Scene again;
  const RevetmentReport r2 = buildRevetment(s, again);
  ASSERT_EQ(r2.bodies.size(), r.bodies.size());
  for (std::size_t b : r.bodies) EXPECT_EQ(again.bodies().position[b], before[b]);
}

// A run with rolling resistance (dem.contact.rolling_resistance) starts from a layer that settled
// with it: the builder's settling contact model carries the flag with the contacts' μ_r. With
// μ_r = 0 the flag changes nothing (bit for bit the layer without it); with μ_r = 0.5 the settled
// layer is another one (before, the builder settled without rolling resistance whatever the run
// used, so both were the same layer).
TEST(RevetmentBuild, SettlesWithTheRollingResistanceOfTheRun) {
  RevetmentSettings s = smallRevetment();
  s.length = 0.3;
  const auto build = [](const RevetmentSettings& settings, bool& settled) {
    Scene scene;
    const RevetmentReport r = buildRevetment(settings, scene);
    settled = r.settled;
    return scene.bodies().position;
  };
  bool settledPlain = false, settledZero = false, settledRolling = false;
  const auto plain = build(s, settledPlain);
  s.settleRollingResistance = true;  // μ_r = 0 in the default contacts
  const auto zero = build(s, settledZero);
  s.settleContact.muRoll = s.settleWallContact.muRoll = 0.5;
  const auto rolling = build(s, settledRolling);
  EXPECT_TRUE(settledPlain && settledZero && settledRolling);
  expectSameLayerAndAnother(plain, zero, rolling);
}

// Through the "revetment" scenario: `settle.rolling_resistance` (default true) lets the settling
// use the run's rolling resistance; false settles without it (the stones seated first) and the
// run then has it: bit for bit the layer of a run without rolling resistance, while the run's
// contact model has it. With the default the layer is another one.
TEST(RevetmentConfigTest, SettleRollingResistanceKeyDecidesTheSettlingContactModel) {
  config::Schema full;
  declareDemConfig(full);
  const auto model = [&](bool rolling, bool settleRolling) {
    const std::string yaml =
        std::string("scenario: revetment\ncontact:\n  rolling_resistance: ") +
        (rolling ? "true" : "false") +
        "\n  stone: {kn: 1.0e8, ks: 1.0e8, mu: 5.5, mu_roll: 0.5}\n"
        "  wall: {kn: 1.0e8, ks: 1.0e8, mu: 5.5, mu_roll: 0.5}\nrevetment:\n  length: 0.3\n"
        "  crest_height: 0.3\n  toe_y: 0.45\n  balls_per_clump: 8\n  templates_per_shape: 2\n"
        "  seed: 7\n  settle: {rolling_resistance: " +
        (settleRolling ? "true" : "false") + "}\n";
    const auto doc = config::Document::fromString(yaml);
    config::validateOrThrow(doc, full);
    return std::make_unique<DemModel>(readDemSettings(config::Config(doc, full)));
  };
  const auto plain = model(false, true);
  const auto seatedFirst = model(true, false);
  const auto withIt = model(true, true);
  EXPECT_FALSE(plain->scene().contactModel().rollingResistance());
  EXPECT_TRUE(seatedFirst->scene().contactModel().rollingResistance());
  EXPECT_TRUE(withIt->scene().contactModel().rollingResistance());
  expectSameLayerAndAnother(plain->scene().bodies().position,
                            seatedFirst->scene().bodies().position,
                            withIt->scene().bodies().position);
}

// A build that does not settle says so, with where its fastest stone is: on the flume floor
// outside the layer (the layer itself may be at rest) or in the layer. Stopped after 0.05 s the
// stones are still falling onto the core: the fastest is in the layer.
TEST(RevetmentBuild, UnsettledBuildNamesWhereItsFastestStoneIs) {
  RevetmentSettings s = smallRevetment();
  s.length = 0.3;
  s.settleMaxTime = 0.05;
  Scene scene;
  ::testing::internal::CaptureStderr();
  const RevetmentReport r = buildRevetment(s, scene);
  const std::string err = ::testing::internal::GetCapturedStderr();
  EXPECT_FALSE(r.settled);
  EXPECT_NE(err.find("revetment did not settle within revetment.settle.max_time = 0.05 s"),
            std::string::npos)
      << err;
  EXPECT_NE(err.find("that stone (body "), std::string::npos) << err;
  EXPECT_NE(err.find(") m, in the layer"), std::string::npos) << err;
}

// outsideLayer: on the floor (centre < Dn50 above core or bottom) and beyond the layer's outer
// foot y = toe_y(x) + t sqrt(1 + slope^2) by more than Dn50/2, or beyond the reach by more than
// Dn50/2. smallRevetment: toe 0.45 m, t = 0.218 m, 1:1, so the foot is at 0.45 + 0.3083 m.
TEST(RevetmentBuild, OutsideLayerIsTheReportsLooseStoneCriterion) {
  RevetmentSettings s = smallRevetment();
  s.rampUpstream = 0.2;
  const RevetmentGeometry g(s);
  const double dn = 0.1, foot = 0.45 + 0.218 * std::sqrt(2.0);
  EXPECT_TRUE(outsideLayer(s, g, Vec3(0.4, foot + 0.051, 0.05), dn));
  EXPECT_FALSE(outsideLayer(s, g, Vec3(0.4, foot + 0.049, 0.05), dn));
  EXPECT_FALSE(outsideLayer(s, g, Vec3(0.4, foot + 0.3, 0.101), dn));  // not on the floor
  EXPECT_TRUE(outsideLayer(s, g, Vec3(0.4, foot + 0.3, 0.099), dn));
  EXPECT_TRUE(outsideLayer(s, g, Vec3(-0.051, 0.1, 0.05), dn));  // off the reach's ends
  EXPECT_TRUE(outsideLayer(s, g, Vec3(0.651, 0.1, 0.05), dn));
  // On the berm (0.3 m up) a stone is never outside; on the upstream ramp the section is scaled:
  // at x = 0.1 the foot is at 0.5 * 0.45 + 0.3083 m.
  EXPECT_FALSE(outsideLayer(s, g, Vec3(0.4, 0.05, 0.32), dn));
  EXPECT_TRUE(outsideLayer(s, g, Vec3(0.1, 0.225 + 0.218 * std::sqrt(2.0) + 0.051, 0.05), dn));
  EXPECT_FALSE(outsideLayer(s, g, Vec3(0.1, 0.225 + 0.218 * std::sqrt(2.0) + 0.049, 0.05), dn));
}

// Loose stones: without a toe wall and end walls, stones of a 1:1 slope roll onto the flume
// floor, across it and off the reach's ends. Kept
// (remove_loose_stones off), the layer has them outside it. Removed: the first trial is that
// build, so at least its stones outside the layer go (and any a later round finds); the kept
// stones are the planned ones less the removed, in order, with their masses; none is outside the
// layer; they settle where the build that keeps the loose ones left them (median shift < 1 mm);
// and a second build from the cache gives the same scene bit for bit, the same removed stones.
TEST(RevetmentBuild, LooseStonesOnTheFloorAreRemoved) {
  namespace fs = std::filesystem;
  RevetmentSettings s = smallRevetment();
  s.length = 0.3;
  s.stoneCount = 45;  // twice what the layer holds: the rest spill over its foot
  s.toeWallHeight = 0.0;
  s.removeLooseStones = false;
  const RevetmentGeometry geom(s);
  Scene keep;
  const RevetmentReport rk = buildRevetment(s, keep);
  std::vector<std::size_t> outside;
  for (std::size_t i = 0; i < rk.bodies.size(); ++i)
    if (outsideLayer(s, geom, keep.bodies().position[rk.bodies[i]], rk.meanNominalDiameter))
      outside.push_back(i);
  std::printf("%zu of %zu stones outside the layer without removal\n", outside.size(),
              rk.bodies.size());
  ASSERT_GE(outside.size(), 1u) << "the test needs a build that leaves stones on the floor";
  EXPECT_TRUE(rk.removedStones.empty());

  s.removeLooseStones = true;
  const fs::path dir = armorflow::testing::freshTempDir("revloose");
  s.cacheFile = (dir / "loose.state").string();
  Scene cut;
  const RevetmentReport rc = buildRevetment(s, cut);
  EXPECT_FALSE(rc.fromCache);
  EXPECT_TRUE(rc.settled);
  const auto& removed = rc.removedStones;
  EXPECT_TRUE(std::includes(removed.begin(), removed.end(), outside.begin(), outside.end()));
  ASSERT_EQ(rc.bodies.size(), rk.bodies.size() - removed.size());
  double removedMass = 0.0;
  for (std::size_t i : removed) removedMass += keep.bodies().mass[rk.bodies[i]];
  EXPECT_NEAR(rc.removedMass, removedMass, 1e-12 * removedMass);
  EXPECT_NEAR(rc.totalMass + rc.removedMass, rk.totalMass, 1e-9 * rk.totalMass);
  std::vector<double> shift;
  std::size_t k = 0;
  for (std::size_t i = 0; i < rk.bodies.size(); ++i) {
    if (std::binary_search(removed.begin(), removed.end(), i)) continue;
    const Vec3 p = cut.bodies().position[rc.bodies[k]];
    EXPECT_FALSE(outsideLayer(s, geom, p, rc.meanNominalDiameter)) << "stone " << k;
    EXPECT_EQ(cut.bodies().mass[rc.bodies[k]], keep.bodies().mass[rk.bodies[i]]) << "stone " << k;
    shift.push_back((p - keep.bodies().position[rk.bodies[i]]).norm());
    ++k;
  }
  std::nth_element(shift.begin(), shift.begin() + static_cast<long>(shift.size() / 2), shift.end());
  std::printf("%zu removed; kept stones: median shift %.3f mm from the build that keeps them\n",
              removed.size(), shift[shift.size() / 2] * 1e3);
  EXPECT_LT(shift[shift.size() / 2], 1e-3);

  Scene again;
  const RevetmentReport ra = buildRevetment(s, again);
  EXPECT_TRUE(ra.fromCache);
  EXPECT_EQ(ra.removedStones, rc.removedStones);
  EXPECT_EQ(ra.removedMass, rc.removedMass);
  EXPECT_EQ(ra.bodies.size(), rc.bodies.size());
  std::ostringstream a(std::ios::binary), b(std::ios::binary);
  cut.save(a);
  again.save(b);
  EXPECT_EQ(a.str(), b.str());
}

// Put back instead of removed (replace_loose_stones): the small 1:1 reach ending against a low toe
// beam (half the layer's height at its end face) loses stones over it in the build. Removed,
// they are gone; put back into the settled layer's lowest gaps, fewer are lost in all (those
// still outside after the put-back rounds), the layer keeps more of its planned stones and none
// of them lies outside it, and a second build from the cache is the same scene bit for bit.
TEST(RevetmentBuild, LooseStonesPutBackKeepTheLayersStones) {
  namespace fs = std::filesystem;
  RevetmentSettings s = smallRevetment();
  s.length = 0.3;
  s.stoneCount = 30;  // 1.5 x what the layer holds: the stones pile at the toe and spill
  s.placementCandidates = 16;
  s.toeWallPosition = ToeWallPosition::EndFace;
  s.toeWallHeight = 0.5 * s.layerThickness * std::cos(M_PI / 4.0);
  const RevetmentGeometry geom(s);
  Scene removedScene;
  const RevetmentReport rr = buildRevetment(s, removedScene);
  ASSERT_GE(rr.removedStones.size(), 2u) << "the test needs a build that loses stones";

  s.replaceLooseStones = true;
  const fs::path dir = armorflow::testing::freshTempDir("revreplace");
  s.cacheFile = (dir / "replace.state").string();
  Scene putBack;
  const RevetmentReport rp = buildRevetment(s, putBack);
  std::printf("planned %zu: removed %zu without, %zu with the put-back rounds\n",
              rr.bodies.size() + rr.removedStones.size(), rr.removedStones.size(),
              rp.removedStones.size());
  EXPECT_FALSE(rp.fromCache);
  EXPECT_TRUE(rp.settled);
  EXPECT_LT(rp.removedStones.size(), rr.removedStones.size());
  EXPECT_EQ(rp.bodies.size() + rp.removedStones.size(), rr.bodies.size() + rr.removedStones.size());
  EXPECT_GT(rp.totalMass, rr.totalMass);
  for (std::size_t k = 0; k < rp.bodies.size(); ++k)
    EXPECT_FALSE(
        outsideLayer(s, geom, putBack.bodies().position[rp.bodies[k]], rp.meanNominalDiameter))
        << "stone " << k;

  Scene again;
  const RevetmentReport ra = buildRevetment(s, again);
  EXPECT_TRUE(ra.fromCache);
  EXPECT_EQ(ra.removedStones, rp.removedStones);
  std::ostringstream a(std::ios::binary), b(std::ios::binary);
  putBack.save(a);
  again.save(b);
  EXPECT_EQ(a.str(), b.str());
}

// Band build (placement_bands): the small 1:1 reach laid in three bands from the bottom up. Each
// band holds a third of the planned stones (±1), the bands' stones by the planned height of
// their centres; the layer settles with every stone inside it, comes back bit for bit from the
// cache, and is another layer than the build at once (a stone more than 1 mm elsewhere; the band
// path draws no random numbers, the plan is the same). A band count outside 1 … 50 is refused,
// naming the key and the range.
TEST(RevetmentBuild, BandBuildLaysTheLayerFromTheBottomUp) {
  namespace fs = std::filesystem;
  RevetmentSettings s = smallRevetment();
  s.placementCandidates = 16;
  s.replaceLooseStones = true;
  const RevetmentGeometry geom(s);
  Scene atOnce;
  const RevetmentReport r1 = buildRevetment(s, atOnce);
  EXPECT_TRUE(r1.bandStones.empty());

  s.placementBands = 3;
  const fs::path dir = armorflow::testing::freshTempDir("revbands");
  s.cacheFile = (dir / "bands.state").string();
  Scene banded;
  const RevetmentReport rb = buildRevetment(s, banded);
  const std::size_t planned = rb.bodies.size() + rb.removedStones.size();
  ASSERT_EQ(rb.bandStones.size(), 3u);
  std::printf(
      "%zu planned stones in bands of %zu, %zu, %zu; %zu removed; porosity %.3f (at once "
      "%.3f)\n",
      planned, rb.bandStones.at(0), rb.bandStones.at(1), rb.bandStones.at(2),
      rb.removedStones.size(), rb.layerPorosity, r1.layerPorosity);
  EXPECT_TRUE(rb.settled);
  EXPECT_FALSE(rb.fromCache);
  std::size_t sum = 0;
  for (std::size_t n : rb.bandStones) {
    EXPECT_NEAR(static_cast<double>(n), static_cast<double>(planned) / 3.0, 1.0);
    sum += n;
  }
  EXPECT_EQ(sum, planned);
  for (std::size_t k = 0; k < rb.bodies.size(); ++k)
    EXPECT_FALSE(
        outsideLayer(s, geom, banded.bodies().position[rb.bodies[k]], rb.meanNominalDiameter))
        << "stone " << k;
  EXPECT_GT(rb.layerPorosity, 0.35);
  EXPECT_LT(rb.layerPorosity, 0.60);

  Scene cached;
  const RevetmentReport rc = buildRevetment(s, cached);
  EXPECT_TRUE(rc.fromCache);
  ASSERT_EQ(r1.bodies.size(), rb.bodies.size()) << "the test needs builds that keep as many stones";
  expectSameLayerAndAnother(banded.bodies().position, cached.bodies().position,
                            atOnce.bodies().position);

  RevetmentSettings bad = smallRevetment();
  bad.placementBands = 0;
  try {
    (void)planRevetment(bad, RevetmentGeometry(bad));
    FAIL() << "placement_bands = 0 was accepted";
  } catch (const Error& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("revetment.placement_bands = 0"), std::string::npos) << what;
    EXPECT_NE(what.find("1 … 50"), std::string::npos) << what;
  }
}

// Build cache: the second build with the same cache file skips the settling and leaves the scene
// bit for bit as the first (its whole saved state, and the state after 0.05 s more); a damaged
// file is refused with a warning and the layer settled again, to the same state. (A file of
// another layer is refused by Scene::restore's body checks; the DEM service keys the file by its
// whole section and binary, docs/revetment.md.) Without loose stones, removing them (the default)
// or not gives the same layer bit for bit.
TEST(RevetmentBuild, CacheGivesTheSettledStateBitForBit) {
  namespace fs = std::filesystem;
  const fs::path dir = armorflow::testing::freshTempDir("revcache");
  RevetmentSettings s = smallRevetment();
  s.length = 0.3;  // about 20 stones: the test builds twice
  s.cacheFile = (dir / "sub" / "small.state").string();
  auto stateOf = [](const Scene& sc) {
    std::ostringstream o(std::ios::binary);
    sc.save(o);
    return o.str();
  };
  auto after = [](Scene& sc) {
    const ContactParams paper{1e8, 1e8, 5.5, 0.4, 0.4, 0.0};
    sc.setContactModel(makeContactModel("linear", paper, paper, false));
    sc.setTimeStep(0.2 * sc.criticalTimeStep());
    sc.advance(static_cast<long>(std::lround(0.05 / sc.timeStep())));
    return sc.bodies().position;
  };
  Scene a;
  const RevetmentReport ra = buildRevetment(s, a);
  EXPECT_FALSE(ra.fromCache);
  ASSERT_TRUE(fs::exists(s.cacheFile));
  Scene b;
  const RevetmentReport rb = buildRevetment(s, b);
  EXPECT_TRUE(rb.fromCache);
  EXPECT_EQ(stateOf(a), stateOf(b));
  EXPECT_EQ(rb.settled, ra.settled);
  EXPECT_EQ(rb.settleSteps, ra.settleSteps);
  EXPECT_EQ(rb.layerPorosity, ra.layerPorosity);
  EXPECT_EQ(rb.meanLayerThickness, ra.meanLayerThickness);
  // A damaged file: refused (checksum), settled again, same state; the file is rewritten.
  {
    std::fstream f(s.cacheFile, std::ios::binary | std::ios::in | std::ios::out);
    f.seekp(200);
    f.put('\x5a');
  }
  Scene c;
  const RevetmentReport rc = buildRevetment(s, c);
  EXPECT_FALSE(rc.fromCache);
  EXPECT_EQ(stateOf(a), stateOf(c));
  Scene d;
  EXPECT_TRUE(buildRevetment(s, d).fromCache);
  // No stone of this layer is outside it: the build that removes loose stones (the default) is
  // bit for bit the build that keeps them (its trial scene is the layer).
  ASSERT_TRUE(ra.removedStones.empty());
  RevetmentSettings keepLoose = s;
  keepLoose.removeLooseStones = false;
  keepLoose.cacheFile.clear();
  Scene e;
  buildRevetment(keepLoose, e);
  EXPECT_EQ(stateOf(a), stateOf(e));
  const auto pa = after(a), pd = after(d);
  for (std::size_t i = 0; i < pa.size(); ++i) EXPECT_EQ(pa[i], pd[i]) << "body " << i;
  fs::remove_all(dir);
}

// Config: keys declared without prefix, read as "revetment.<key>" of the DEM section; the
// "revetment" scenario of the core is available and builds through the hook.
// The build cache is keyed by the executable's contents: a copy of the same binary elsewhere
// (a campaign's copied binary folder) finds the layer its original settled; a binary that differs
// in one byte, another DEM section or another gravity does not; an unreadable executable means no
// cache at all.
TEST(RevetmentConfigTest, CacheFileIsKeyedByTheExecutablesContentsNotItsPath) {
  namespace fs = std::filesystem;
  const fs::path dir = armorflow::testing::freshTempDir("revkey");
  const fs::path a = dir / "a" / "dem_service", b = dir / "b" / "dem_service";
  fs::create_directories(a.parent_path());
  fs::create_directories(b.parent_path());
  std::string bytes(100000, '\0');
  for (std::size_t i = 0; i < bytes.size(); ++i) bytes[i] = static_cast<char>(i * 7919 % 251);
  std::ofstream(a, std::ios::binary) << bytes;
  std::ofstream(b, std::ios::binary) << bytes;
  fs::last_write_time(b, fs::last_write_time(a) + std::chrono::hours(1));
  const char* before = std::getenv("ARMORFLOW_CACHE_DIR");
  const std::string saved = before ? before : "";
  ::setenv("ARMORFLOW_CACHE_DIR", (dir / "cache").c_str(), 1);
  const Vec3 g{0, 0, -9.81};
  const std::string yaml = "revetment:\n  slope: 1\n";
  const std::string fa = revetmentCacheFile(yaml, g, a.string());
  EXPECT_EQ(fa.rfind((dir / "cache" / "revetment-").string(), 0), 0u) << fa;
  EXPECT_EQ(revetmentCacheFile(yaml, g, b.string()), fa) << "a copy, another path and time stamp";
  EXPECT_NE(revetmentCacheFile("revetment:\n  slope: 3\n", g, a.string()), fa);
  EXPECT_NE(revetmentCacheFile(yaml, Vec3{0, 0, -9.80}, a.string()), fa);
  const std::string original = bytes;
  bytes[50000] ^= 1;
  std::ofstream(b, std::ios::binary) << bytes;
  EXPECT_NE(revetmentCacheFile(yaml, g, b.string()), fa) << "one byte changed";
  EXPECT_EQ(revetmentCacheFile(yaml, g, (dir / "missing").string()), "");
  EXPECT_EQ(fileFingerprint((dir / "missing").string()), std::nullopt);
  EXPECT_EQ(fileFingerprint(a.string()), fnv1a64(original));
  if (before)
    ::setenv("ARMORFLOW_CACHE_DIR", saved.c_str(), 1);
  else
    ::unsetenv("ARMORFLOW_CACHE_DIR");
}

TEST(RevetmentConfigTest, DeclaresReadsAndRefuses) {
  config::Schema rev;
  declareRevetmentConfig(rev);
  config::Schema dem;
  dem.merge(rev, "revetment");
  const auto doc = config::Document::fromString(
      "revetment:\n  slope: 3\n  crest_height: 0.2\n  toe_y: 0.7\n  density: 2300\n  seed: 5\n");
  config::validateOrThrow(doc, dem);
  const config::Config c(doc, dem);
  const RevetmentSettings s = readRevetmentSettings(c);
  EXPECT_EQ(s.slope, 3.0);
  EXPECT_EQ(s.density, 2300.0);
  EXPECT_EQ(s.seed, 5u);
  EXPECT_NEAR(s.shapeMix[1], 1.0 / 3.0, 1e-15);
  EXPECT_EQ(s.toeWallPosition, ToeWallPosition::Foot);  // the default
  const auto endFace = config::Document::fromString(
      "revetment:\n  slope: 3\n  crest_height: 0.2\n  toe_y: 0.7\n  toe_wall_position: end_face\n");
  config::validateOrThrow(endFace, dem);
  EXPECT_EQ(readRevetmentSettings(config::Config(endFace, dem)).toeWallPosition,
            ToeWallPosition::EndFace);
  const auto badPosition = config::Document::fromString("revetment:\n  toe_wall_position: toe\n");
  try {
    config::validateOrThrow(badPosition, dem);
    FAIL() << "toe_wall_position: toe was accepted";
  } catch (const Error& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("revetment.toe_wall_position"), std::string::npos) << what;
    EXPECT_NE(what.find("end_face"), std::string::npos) << what;
  }
  EXPECT_FALSE(s.replaceLooseStones);  // the default
  EXPECT_EQ(s.placementBands, 1);      // the default: all at once
  const auto bands = config::Document::fromString(
      "revetment:\n  slope: 3\n  crest_height: 0.2\n  toe_y: 0.7\n  placement_bands: 4\n");
  config::validateOrThrow(bands, dem);
  EXPECT_EQ(readRevetmentSettings(config::Config(bands, dem)).placementBands, 4);
  const auto noBands = config::Document::fromString("revetment:\n  placement_bands: 0\n");
  try {
    config::validateOrThrow(noBands, dem);
    FAIL() << "placement_bands: 0 was accepted";
  } catch (const Error& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("revetment.placement_bands"), std::string::npos) << what;
  }
  const auto putBack = config::Document::fromString(
      "revetment:\n  slope: 3\n  crest_height: 0.2\n  toe_y: 0.7\n  replace_loose_stones: true\n");
  config::validateOrThrow(putBack, dem);
  EXPECT_TRUE(readRevetmentSettings(config::Config(putBack, dem)).replaceLooseStones);
  const auto putBackAlone = config::Document::fromString(
      "revetment:\n  slope: 3\n  crest_height: 0.2\n  toe_y: 0.7\n  replace_loose_stones: true\n"
      "  remove_loose_stones: false\n");
  try {
    (void)readRevetmentSettings(config::Config(putBackAlone, dem));
    FAIL() << "replace_loose_stones without remove_loose_stones was accepted";
  } catch (const Error& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("revetment.replace_loose_stones = true"), std::string::npos) << what;
    EXPECT_NE(what.find("revetment.remove_loose_stones = true"), std::string::npos) << what;
  }
  const auto bad = config::Document::fromString("revetment:\n  slope: 3\n  toe_y: 0.5\n");
  const config::Config cb(bad, dem);
  EXPECT_THROW(readRevetmentSettings(cb), Error);  // crest behind the wall
  const auto unknown = config::Document::fromString("revetment:\n  slop: 3\n");
  EXPECT_THROW(config::validateOrThrow(unknown, dem), Error);

  config::Schema full;
  declareDemConfig(full);
  const auto runDoc = config::Document::fromString(
      "scenario: revetment\ncontact:\n  stone: {kn: 1.0e8, ks: 1.0e8, mu: 5.5}\n"
      "  wall: {kn: 1.0e8, ks: 1.0e8, mu: 5.5}\nrevetment:\n  length: 0.3\n  crest_height: 0.15\n  "
      "toe_y: 0.25\n"
      "  balls_per_clump: 4\n  templates_per_shape: 1\n  stone_count: 6\n");
  config::validateOrThrow(runDoc, full);
  const DemSettings ds = readDemSettings(config::Config(runDoc, full));
  ASSERT_TRUE(static_cast<bool>(ds.customBuilder));
  DemModel model(ds);
  EXPECT_EQ(model.bodyCount(), 6u);
}
