// The tilt test of a run config's revetment (dem_service/engine TiltTest.hpp): the layer is built
// (or taken from its build cache) as the run would start from it, then gravity is turned about the
// flume axis x in steps so that the slope grows steeper (gravity (0, g sin θ, −g cos θ): the slope
// descends towards +y), held at each angle, and the layer stones displaced beyond 0.25 / 0.5 /
// 1 Dn50 from where the build left them are counted. The slope angle at which the layer starts to
// move is its angle of stability under its own weight: what the side-slope factor's φ is for the
// flume's stones (45° in the reference summary). With --direction flow gravity is turned about −y
// instead, (g sin θ, 0, −g cos θ): every stone is pushed along the flow by tan θ of its weight's
// normal part, a uniform stand-in for the drag, and the side slope acts as it does under the
// flow (the side-slope factor's case). No fluid. docs/flume.md, "The layers under their own
// weight".
//
//   bench_tilt configs/flume/flume-1to1.yaml [--direction slope|flow] [--increment 2] [--max 40]
//              [--hold 0.5] [--threads 2] [--stop 0.05] [key=value ...]   (full-run keys, as --set)
//
// The built layer is cached as dem_service caches it (dem.revetment.cache, keyed by the dem
// section, gravity and this executable; $ARMORFLOW_CACHE_DIR, else ~/.cache/armorflow).
#include <CLI/CLI.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "DemSection.hpp"
#include "armorflow/common/Config.hpp"
#include "armorflow/common/Error.hpp"
#include "armorflow/dem/ContactModelRegistry.hpp"
#include "armorflow/dem/DemModel.hpp"
#include "armorflow/dem/Revetment.hpp"
#include "armorflow/dem/RevetmentConfig.hpp"
#include "armorflow/dem/RevetmentGeometry.hpp"
#include "armorflow/dem/TiltTest.hpp"

using namespace armorflow;

int main(int argc, char** argv) {
  CLI::App app{"Tilt test of a run config's revetment: the slope angle at which the layer moves"};
  std::string configPath;
  std::vector<std::string> overrides;
  dem::TiltSchedule t;
  t.increment = 2.0;
  t.maxTilt = 40.0;
  t.hold = 0.5;
  t.stopFraction = 0.05;
  int threads = 1;
  std::string direction = "slope";
  double muRoll = -1.0;
  app.add_option("config", configPath, "run config (YAML) with a dem section, scenario revetment")
      ->required();
  app.add_option("overrides", overrides, "key=value overrides of the run config, as --set");
  app.add_option("--increment", t.increment, "tilt increment, deg")->capture_default_str();
  app.add_option("--max", t.maxTilt, "largest tilt, deg")->capture_default_str();
  app.add_option("--hold", t.hold, "simulated time held at each tilt, s")->capture_default_str();
  app.add_option("--stop", t.stopFraction,
                 "stop when this fraction of the layer is beyond 1 Dn50 (0: never)")
      ->capture_default_str();
  app.add_option("--threads", threads, "OpenMP threads")->capture_default_str();
  app.add_option("--direction", direction,
                 "slope: steeper slope (about x); flow: pushed along the flow +x (about -y)")
      ->check(CLI::IsMember({"slope", "flow"}))
      ->capture_default_str();
  app.add_option("--mu-roll", muRoll,
                 "what-if: tilt with rolling resistance of this mu_r on every contact, switched on "
                 "after the layer settled without it (default: the config's contact model)")
      ->check(CLI::Range(0.0, 100.0));
  CLI11_PARSE(app, argc, argv);
  try {
    const bench::DemSection section = bench::loadDemSection(configPath, overrides);
    const config::Config cfg = section.config();
    dem::DemSettings settings = section.settings;
    if (settings.scenario != "revetment")
      throw configError(configPath + ": dem.scenario = " + settings.scenario +
                        ", expected revetment");
    settings.threads = threads;
    if (cfg.boolean("revetment.cache"))
      settings.buildCacheFile = dem::revetmentCacheFile(section.yaml, settings.gravity);
    const dem::RevetmentSettings rs = dem::readRevetmentSettings(cfg);
    const dem::RevetmentGeometry geom(rs);

    const auto wall0 = std::chrono::steady_clock::now();
    dem::DemModel model(settings);  // builds the layer (the log line has its figures)
    const auto snaps = model.bodies();
    std::vector<double> diameters;
    for (const auto& s : snaps) diameters.push_back(s.diameter);
    std::nth_element(diameters.begin(), diameters.begin() + diameters.size() / 2, diameters.end());
    const double dn50 = diameters.empty() ? 0.0 : diameters[diameters.size() / 2];
    std::vector<std::size_t> layer;
    for (std::size_t i = 0; i < snaps.size(); ++i)
      if (!dem::outsideLayer(rs, geom, snaps[i].position, dn50)) layer.push_back(i);
    const double slopeDeg = std::atan(1.0 / rs.slope) * 180.0 / M_PI;
    std::printf(
        "layer: %zu stones (%zu bodies), Dn50 %.4f m, slope 1:%g = %.2f deg, mu %g / %g "
        "(stone / wall), dt %.3g s, build %.1f s wall\n",
        layer.size(), snaps.size(), dn50, rs.slope, slopeDeg, settings.stone.mu, settings.wall.mu,
        model.timeStep(),
        std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count());
    if (muRoll >= 0.0) {  // the layer as settled, then the rolling resistance on
      dem::ContactParams stone = settings.stone, wall = settings.wall;
      stone.muRoll = wall.muRoll = muRoll;
      model.scene().setContactModel(
          dem::makeContactModel(settings.contactModel, stone, wall, true));
      std::printf("what-if: rolling resistance mu_r = %g on every contact from now on\n", muRoll);
    }
    const bool flow = direction == "flow";
    t.axis = flow ? Vec3(0.0, -1.0, 0.0) : Vec3::UnitX();
    std::printf("tilted %s\n", flow ? "about -y: gravity (g sin t, 0, -g cos t), along the flow"
                                    : "about x: gravity (0, g sin t, -g cos t), down the slope");
    t.thresholds = {0.25 * dn50, 0.5 * dn50, dn50};
    // Second column: the slope angle (slope) or the along-flow load over the weight, tan t (flow).
    std::printf("%6s %7s %6s %6s %6s %9s %9s %8s %9s %7s\n", "tilt", flow ? "tan_t" : "slope",
                ">.25D", ">.5D", ">1D", "max_m", "median_m", "vmax", "KE_J", "wall_s");
    const auto wall1 = std::chrono::steady_clock::now();
    // Where the stones started that are beyond 0.5 Dn50 for the first time (up to 8 per angle).
    // ... and the first angle at which a stone that lay in the full section (not on a ramp) is.
    std::vector<char> reported(layer.size(), 0);
    double firstFull = -1.0;
    const auto& bodies = model.scene().bodies();
    const auto rows = dem::runTiltTest(model.scene(), layer, t, [&](const dem::TiltRow& r) {
      std::printf("%6.1f %7.2f %6zu %6zu %6zu %9.4f %9.5f %8.4f %9.3g %7.0f\n", r.tilt,
                  flow ? std::tan(r.tilt * M_PI / 180.0) : slopeDeg + r.tilt, r.beyond[0],
                  r.beyond[1], r.beyond[2], r.maxDisplacement, r.medianDisplacement, r.maxSpeed,
                  r.kineticEnergy,
                  std::chrono::duration<double>(std::chrono::steady_clock::now() - wall1).count());
      int listed = 0;
      for (std::size_t j = 0; j < layer.size(); ++j) {
        const Vec3& p0 = snaps[layer[j]].position;
        if (reported[j] || (bodies.position[layer[j]] - p0).norm() <= 0.5 * dn50) continue;
        reported[j] = 1;
        if (firstFull < 0.0 && p0.x() >= geom.fullBegin() && p0.x() <= geom.fullEnd())
          firstFull = r.tilt;
        if (listed++ < 8)
          std::printf(
              "         moved: body %zu from (%.3f, %.3f, %.3f) m, normal distance %.3f m\n",
              layer[j], p0.x(), p0.y(), p0.z(), geom.normalDistance(p0));
      }
      if (listed > 8) std::printf("         moved: … and %d more\n", listed - 8);
      std::fflush(stdout);
    });
    const auto first = dem::firstTiltBeyond(rows, 1, 1);
    const auto many = dem::firstTiltBeyond(
        rows, 1, static_cast<std::size_t>(std::ceil(0.05 * static_cast<double>(layer.size()))));
    const auto at = [&](double tilt) {
      if (tilt < 0.0) return std::string("not reached");
      char b[96];
      if (flow)
        std::snprintf(b, sizeof b, "at tilt %.1f deg (along-flow load tan t = %.3f of the weight)",
                      tilt, std::tan(tilt * M_PI / 180.0));
      else
        std::snprintf(b, sizeof b, "at slope %.2f deg", slopeDeg + tilt);
      return std::string(b);
    };
    std::printf(
        "first stone beyond 0.5 Dn50 %s; first in the full section %s; 5 %% of the layer %s\n",
        at(first ? first->tilt : -1.0).c_str(), at(firstFull).c_str(),
        at(many ? many->tilt : -1.0).c_str());
  } catch (const Error& e) {
    std::fprintf(stderr, "error: %s\n", e.what());
    return static_cast<int>(e.code());
  }
  return 0;
}
