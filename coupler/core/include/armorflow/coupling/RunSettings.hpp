#pragma once
// The run-level configuration: everything the coupler itself needs (grid, fluid, flow schedule,
// stages, time-step rules, services, output). The solver sections ("dem", "cfd") and the force
// settings ("coupling.forces") are declared by their libraries and merged in runSchema().
#include <string>
#include <vector>

#include "armorflow/common/Config.hpp"
#include "armorflow/common/GridSpec.hpp"
#include "armorflow/coupling/TimeStepPlanner.hpp"
#include "armorflow/coupling/SecuritySettings.hpp"

namespace armorflow::coupling {

struct FlowStep {
  double velocity = 0;  // m/s, bulk inlet velocity
  double duration = 0;  // s of coupled flow
};

struct ServiceSettings {
  std::string name;             // "dem_service" / "cfd_service"
  bool launch = true;           // start it as a child process (false: connect to `endpoint`)
  std::vector<std::string> command;  // program and arguments; {endpoint} is replaced
  std::string endpoint;         // "auto" = ipc:// in the run directory
  std::string solver;           // cfd: "armorflow" (validated section) or "external" (opaque)
};

struct PreflowSettings {
  bool enabled = true;
  double maxTime = 10;          // s of simulated pre-flow per flow step at most
  double minTime = 0;           // s
  double residualTolerance = 1e-4;
  double probeChangeTolerance = 1e-3;  // relative change of probe speeds over `window`
  double window = 0.5;          // s
  long stepsPerRequest = 1;     // CFD stable steps per pre-flow request (one exchange each)
};

struct RunSettings {
  std::string file;             // the config file
  std::string name;
  GridSpec grid;
  double fluidDensity = 1000, fluidViscosity = 1e-3;  // kg/m^3, Pa s
  Vec3 gravity{0, 0, -9.81};    // m/s^2
  double startTime = 0;         // s
  std::vector<FlowStep> steps;
  double settleDuration = 0;    // s, flow stopped between (and after) steps
  PreflowSettings preflow;
  bool oneWay = true;
  double oneWayDuration = 0.1;  // s
  double oneWayRamp = 0;        // s, fluid loads on the DEM ramped 0 -> 1 over this (0 = at once)
  std::string scheme = "staggered";  // "staggered" | "parallel"
  TimeStepRules rules;
  double heartbeatTimeout = 10, heartbeatInterval = 0.25, startupTimeout = 30;  // s
  std::int64_t maxMessageBytes = 0;  // 0 = derived from the grid and particle counts
  ServiceSettings dem, cfd;
  SecuritySettings security;    // CURVE per service connection (docs/security.md)
  double outputInterval = 0.5;  // s simulated
  bool outputFields = true, outputParticles = true;
  double progressInterval = 2.0;  // s wall time between progress lines
  double checkpointInterval = 0;  // s simulated between checkpoints (0 = none)
  long checkpointKeep = 3;        // the newest complete checkpoints kept on disk
  std::string demYaml, cfdYaml, forceYaml;  // the sections as YAML text for RunSetup

  double maxInletVelocity() const;
  // Upper bound of the simulated end time (pre-flow at its maximum length).
  double plannedEndTime() const;
};

// The full schema: run keys + the DEM, CFD and force sections. `cfdSolver` selects whether the
// "cfd" section is validated as ArmorFlow's CFD ("armorflow") or passed on opaque ("external").
// Built anew on each call (some 450 keys): a schema of the caller's own.
config::Schema runSchema(const std::string& cfdSolver = "armorflow");
// The same schema built once per process on first use (thread-safe static initialisation) and
// shared, immutable: what readRunSettings() and `armorflow check` validate with. Its default
// nodes are only to be read (yaml-cpp merges the memory of a node assigned into a document, so
// YAML::Clone a default before putting it into one). `cfdSolver` is "armorflow" or "external"
// (anything else is a bug: std::logic_error).
const config::Schema& sharedRunSchema(const std::string& cfdSolver);
// Validates the whole document (throws Error(Config) listing every problem) and reads it.
RunSettings readRunSettings(const config::Document& doc);

}  // namespace armorflow::coupling
