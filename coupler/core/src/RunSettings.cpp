#include "armorflow/coupling/RunSettings.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>

#include "armorflow/common/Endpoint.hpp"
#include "armorflow/common/Error.hpp"
#include "armorflow/common/Log.hpp"
#include "armorflow/coupling/EngineSchemas.hpp"

namespace armorflow::coupling {

double RunSettings::maxInletVelocity() const {
  double u = 0;
  for (const auto& s : steps) u = std::max(u, std::fabs(s.velocity));
  return u;
}

double RunSettings::plannedEndTime() const {
  double t = startTime;
  for (const auto& s : steps) {
    t += (preflow.enabled ? preflow.maxTime : 0.0) + (oneWay ? oneWayDuration : 0.0) + s.duration +
         settleDuration;
  }
  return t;
}

namespace {

config::Schema serviceSchema(const std::string& program, bool withSolver) {
  config::Schema s;
  s.boolean("launch", true,
            "start the service as a child process; false: connect to one already running at "
            "'endpoint' (runs across machines)");
  s.string("endpoint", std::string("auto"),
           "tcp://HOST:PORT or ipc://PATH; 'auto' = an ipc socket in the run directory");
  s.string("program", program,
           "command line to launch, split at spaces; the coupler appends '--listen ENDPOINT'. A "
           "program name without '/' is looked up next to the armorflow executable, then in PATH");
  if (withSolver)
    s.choice("solver", std::string("armorflow"), {"armorflow", "external"},
             "'armorflow': the 'cfd' section is validated as ArmorFlow's CFD; 'external': any "
             "program speaking the protocol, its section is passed on unvalidated");
  return s;
}

}  // namespace

config::Schema runSchema(const std::string& cfdSolver) {
  config::Schema s;
  s.string("run.name", std::string("run"), "name of the run (used in the run directory name)");
  s.number("run.start_time", 0.0, 0.0, 1e9, "s", "simulated start time");
  s.number("run.progress_interval", 2.0, 0.0, 3600.0, "s",
           "wall time between progress lines (0: one line per coupling step)");

  s.vector3("grid.origin", std::array<double, 3>{0, 0, 0}, -1e6, 1e6, "m",
            "lower corner of the CFD grid");
  s.vector3("grid.spacing", std::nullopt, 1e-5, 1e3, "m", "cell size in x, y, z");
  s.numberList("grid.counts", std::nullopt, 1, 4096, 3, 3, "cells",
               "cells in x, y, z (x = flow direction, z = up)");

  s.number("fluid.density", 1000.0, 1.0, 20000.0, "kg/m^3", "fluid density");
  s.number("fluid.viscosity", 1.0e-3, 1e-7, 1e3, "Pa s", "dynamic viscosity");
  s.vector3("gravity", std::array<double, 3>{0, 0, -9.81}, -100, 100, "m/s^2", "gravity");

  config::Schema step;
  step.number("velocity", std::nullopt, -20.0, 20.0, "m/s", "bulk inlet velocity");
  step.number("duration", std::nullopt, 0.0, 1e6, "s", "coupled flow time at this velocity");
  s.list("flow.steps", step, 1, 1000, "the flow schedule: inlet velocity steps");
  s.number("flow.settle_duration", 0.0, 0.0, 1e5, "s",
           "after each step the flow is stopped and the stones settle for this long");

  s.boolean("coupling.preflow.enabled", true,
            "run the CFD alone (DEM held) until the flow is developed before coupling");
  s.number("coupling.preflow.max_time", 10.0, 0.0, 1e5, "s", "pre-flow time limit per step");
  s.number("coupling.preflow.min_time", 0.0, 0.0, 1e5, "s", "pre-flow minimum time");
  s.number("coupling.preflow.residual_tolerance", 1e-4, 0.0, 1.0, "1",
           "developed when the CFD continuity residual is below this ...");
  s.number("coupling.preflow.probe_change_tolerance", 1e-3, 0.0, 1.0, "1",
           "... and every probe speed changed by less than this (relative) over 'window'");
  s.number("coupling.preflow.window", 0.5, 0.0, 1e4, "s", "window for the probe-change test");
  s.integer("coupling.preflow.steps_per_request", 1, 1, 10000,
            "CFD steps (of its own stable step) per pre-flow request: the monitor samples the "
            "residual and the probes after each request");
  s.boolean("coupling.one_way.enabled", true,
            "impose the developed flow on the DEM (frozen flow) before two-way coupling");
  s.number("coupling.one_way.duration", 0.1, 0.0, 1e5, "s", "length of the one-way stage");
  s.number("coupling.one_way.ramp", 0.0, 0.0, 1e5, "s",
           "the fluid loads on the DEM rise from 0 to full over this time at the start of the "
           "one-way stage (half-cosine ramp, within the stage); 0 = at once");
  s.choice("coupling.scheme", std::string("staggered"), {"staggered", "parallel"},
           "staggered: CFD then DEM in each step; parallel: both at once, forces lag one step");
  s.number("coupling.interval", 0.0, 0.0, 10.0, "s",
           "coupling interval; 0 = the largest multiple of the DEM step within the CFD step and "
           "the relaxation rule");
  s.number("coupling.max_relaxation_ratio", 0.005, 1e-6, 10.0, "1",
           "interval / particle relaxation time at most this (acceleration-number rule)");
  s.boolean("coupling.enforce_relaxation_rule", true,
            "refuse an explicit interval that breaks the rule (else only warn)");
  s.number("coupling.heartbeat_timeout", 10.0, 0.2, 3600.0, "s",
           "a service silent for longer (no reply, no heartbeat) is declared hung");
  s.number("coupling.heartbeat_interval", 0.25, 0.01, 60.0, "s",
           "how often a busy service sends a heartbeat");
  s.number("coupling.startup_timeout", 30.0, 0.5, 3600.0, "s",
           "time for a service to answer the hand-shake");
  s.number("coupling.max_message_bytes", 0.0, 0.0, 1.0e11, "bytes",
           "largest frame accepted (ZMQ_MAXMSGSIZE); 0 = derived from grid and particle counts");

  s.merge(serviceSchema("dem_service", false), "services.dem");
  s.merge(serviceSchema("cfd_service", true), "services.cfd");
  addSecuritySchema(s);

  s.number("output.interval", 0.5, 0.0, 1e6, "s", "simulated time between output snapshots");
  s.boolean("output.fields", true, "write the fluid fields at each output");
  s.boolean("output.particles", true, "write the particle states at each output");
  s.number("checkpoint.interval", 0.0, 0.0, 1e6, "s",
           "simulated time between coupled checkpoints of every solver and the coupler "
           "(RUN_DIR/checkpoints, docs/checkpoint.md); 0 = none. 'armorflow resume RUN_DIR' "
           "continues from the latest complete one");
  s.integer("checkpoint.keep", 3, 1, 1000,
            "how many of the newest complete checkpoints are kept on disk");

  addEngineSchemas(s, cfdSolver);
  return s;
}

const config::Schema& sharedRunSchema(const std::string& cfdSolver) {
  static const config::Schema armorflowCfd = runSchema("armorflow");
  static const config::Schema externalCfd = runSchema("external");
  if (cfdSolver == "armorflow") return armorflowCfd;
  if (cfdSolver == "external") return externalCfd;
  std::ostringstream msg;  // (not string concatenation: GCC 12 -Wrestrict false positive)
  msg << "sharedRunSchema: services.cfd.solver '" << cfdSolver
      << "' is neither 'armorflow' nor 'external'";
  throw std::logic_error(msg.str());
}

namespace {
RunSettings readValidated(const config::Document& doc, const config::Schema& schema,
                          const std::string& cfdSolver);
}

RunSettings readRunSettings(const config::Document& doc) {
  // The CFD solver choice decides how the 'cfd' section is validated.
  std::string cfdSolver = "armorflow";
  if (YAML::Node n = doc.at("services.cfd.solver"); n && n.IsScalar()) cfdSolver = n.Scalar();
  if (cfdSolver != "armorflow" && cfdSolver != "external") cfdSolver = "armorflow";  // reported below
  const config::Schema& schema = sharedRunSchema(cfdSolver);
  config::validateOrThrow(doc, schema);
  // Checks across keys come after the schema; their errors name the file too.
  try {
    return readValidated(doc, schema, cfdSolver);
  } catch (const Error& e) {
    if (e.code() != ExitCode::Config) throw;
    throw configError("configuration '" + doc.file() + "' refused:\n  " + e.what());
  }
}

namespace {
RunSettings readValidated(const config::Document& doc, const config::Schema& schema,
                          const std::string& cfdSolver) {
  const config::Config c(doc, schema);
  RunSettings r;
  r.file = doc.file();
  r.name = c.string("run.name");
  r.startTime = c.number("run.start_time");
  r.progressInterval = c.number("run.progress_interval");
  const auto o = c.vector3("grid.origin");
  const auto sp = c.vector3("grid.spacing");
  const auto n = c.numberList("grid.counts");
  for (int d = 0; d < 3; ++d) {
    r.grid.origin[d] = o[static_cast<std::size_t>(d)];
    r.grid.spacing[d] = sp[static_cast<std::size_t>(d)];
    if (std::floor(n[static_cast<std::size_t>(d)]) != n[static_cast<std::size_t>(d)])
      throw configError(c.where("grid.counts") + ": key 'grid.counts' must hold integers");
    r.grid.counts[static_cast<std::size_t>(d)] = static_cast<int>(n[static_cast<std::size_t>(d)]);
  }
  if (r.grid.cellCount() > 50'000'000ULL)
    throw configError(c.where("grid.counts") + ": key 'grid.counts' gives " +
                      std::to_string(r.grid.cellCount()) +
                      " cells; expected at most 5e7 on one CFD process");
  r.fluidDensity = c.number("fluid.density");
  r.fluidViscosity = c.number("fluid.viscosity");
  const auto g = c.vector3("gravity");
  r.gravity = Vec3(g[0], g[1], g[2]);
  for (const auto& item : c.listItems("flow.steps"))
    r.steps.push_back({config::itemNumber(item, "velocity"), config::itemNumber(item, "duration")});
  r.settleDuration = c.number("flow.settle_duration");
  r.preflow.enabled = c.boolean("coupling.preflow.enabled");
  r.preflow.maxTime = c.number("coupling.preflow.max_time");
  r.preflow.minTime = c.number("coupling.preflow.min_time");
  r.preflow.residualTolerance = c.number("coupling.preflow.residual_tolerance");
  r.preflow.probeChangeTolerance = c.number("coupling.preflow.probe_change_tolerance");
  r.preflow.window = c.number("coupling.preflow.window");
  r.preflow.stepsPerRequest = c.integer("coupling.preflow.steps_per_request");
  if (r.preflow.minTime > r.preflow.maxTime)
    throw configError(c.where("coupling.preflow.min_time") +
                      ": key 'coupling.preflow.min_time' = " + std::to_string(r.preflow.minTime) +
                      ": expected at most coupling.preflow.max_time = " +
                      std::to_string(r.preflow.maxTime));
  r.oneWay = c.boolean("coupling.one_way.enabled");
  r.oneWayDuration = c.number("coupling.one_way.duration");
  r.oneWayRamp = c.number("coupling.one_way.ramp");
  if (r.oneWayRamp > 0 && !r.oneWay)
    throw configError(fmt() << c.where("coupling.one_way.ramp") << ": key 'coupling.one_way.ramp' = "
                            << r.oneWayRamp << " s: the load ramp runs in the one-way stage, which coupling.one_way.enabled "
                               "= false switches off; expected 0 or the stage enabled");
  if (r.oneWayRamp > r.oneWayDuration)
    throw configError(fmt() << c.where("coupling.one_way.ramp") << ": key 'coupling.one_way.ramp' = "
                            << r.oneWayRamp << " s: expected at most coupling.one_way.duration = "
                            << r.oneWayDuration << " s (the ramp runs within the stage)");
  // The admittance-filtered fluctuation drag needs ε; ArmorFlow's CFD has it with k-epsilon only
  // (an external CFD is checked by the force model when its flow field arrives).
  if (cfdSolver == "armorflow" && c.boolean("coupling.forces.turbulent_dispersion.enabled") &&
      c.string("coupling.forces.turbulent_dispersion.admittance") == "vickery" &&
      c.string("cfd.turbulence.model") != "k-epsilon")
    throw configError(c.where("coupling.forces.turbulent_dispersion.admittance") +
                      ": key 'coupling.forces.turbulent_dispersion.admittance' = 'vickery' needs "
                      "the k-epsilon dissipation rate, but cfd.turbulence.model = '" +
                      c.string("cfd.turbulence.model") + "'; expected k-epsilon or admittance: none");
  r.scheme = c.string("coupling.scheme");
  r.rules.requestedInterval = c.number("coupling.interval");
  r.rules.maxRelaxationRatio = c.number("coupling.max_relaxation_ratio");
  r.rules.enforceRelaxationRule = c.boolean("coupling.enforce_relaxation_rule");
  r.heartbeatTimeout = c.number("coupling.heartbeat_timeout");
  r.heartbeatInterval = c.number("coupling.heartbeat_interval");
  r.startupTimeout = c.number("coupling.startup_timeout");
  if (r.heartbeatInterval * 2 > r.heartbeatTimeout)
    throw configError(c.where("coupling.heartbeat_interval") +
                      ": key 'coupling.heartbeat_interval' = " +
                      std::to_string(r.heartbeatInterval) +
                      ": expected at most half of coupling.heartbeat_timeout = " +
                      std::to_string(r.heartbeatTimeout));
  r.maxMessageBytes = static_cast<std::int64_t>(c.number("coupling.max_message_bytes"));

  auto readService = [&](const std::string& key, ServiceSettings& s, const std::string& name) {
    s.name = name;
    s.launch = c.boolean(key + ".launch");
    s.endpoint = c.string(key + ".endpoint");
    std::istringstream words(c.string(key + ".program"));
    for (std::string w; words >> w;) s.command.push_back(w);
    if (s.command.empty())
      throw configError(c.where(key + ".program") + ": key '" + key +
                        ".program' is empty: expected a command line");
    if (s.endpoint != "auto") {
      try {
        checkEndpoint(s.endpoint, key + ".endpoint");
      } catch (const Error& e) {
        throw configError(c.where(key + ".endpoint") + ": " + e.what());
      }
    } else if (!s.launch) {
      throw configError(c.where(key + ".endpoint") + ": key '" + key +
                        ".endpoint' = 'auto': a service that is not launched "
                        "(launch: false) needs its endpoint, expected tcp://HOST:PORT or ipc://PATH");
    }
  };
  readService("services.dem", r.dem, "dem_service");
  readService("services.cfd", r.cfd, "cfd_service");
  r.cfd.solver = c.string("services.cfd.solver");
  if (r.dem.endpoint != "auto" && r.dem.endpoint == r.cfd.endpoint)
    throw configError(c.where("services.cfd.endpoint") + ": key 'services.cfd.endpoint' = '" +
                      r.cfd.endpoint + "': the same endpoint as services.dem.endpoint");
  r.security = readSecuritySettings(c, r.dem, r.cfd);

  r.outputInterval = c.number("output.interval");
  r.outputFields = c.boolean("output.fields");
  r.outputParticles = c.boolean("output.particles");
  r.checkpointInterval = c.number("checkpoint.interval");
  r.checkpointKeep = c.integer("checkpoint.keep");

  // Engine sections: validated above; read once here so semantic checks (e.g. a probe outside
  // the grid) also happen before anything starts.
  checkEngineSections(doc, schema, r.grid, cfdSolver);
  auto sectionYaml = [&](const std::string& key) {
    YAML::Node node = doc.at(key);
    if (!node) return std::string("{}");
    YAML::Emitter e;
    e << node;
    return std::string(e.c_str());
  };
  r.demYaml = sectionYaml("dem");
  r.cfdYaml = sectionYaml("cfd");
  r.forceYaml = sectionYaml("coupling.forces");
  return r;
}
}  // namespace

}  // namespace armorflow::coupling
