#pragma once
// The simulated counterparts of the measured records, from a run's results.h5 (docs/output.md).
// The definitions are those of scripts/flume_report.py (docs/flume-outputs.md), one per
// quantity, and tests/analysis checks that both give the same numbers on the same run:
//   flow step   ends at the last snapshot of a run of settle snapshots (stage 4) that follows a
//               two-way stage (3); the initial scan is the first snapshot
//   probes      samples of /probes at the two-way coupling steps of /series with time in
//               (previous scan, this scan]; mean and population standard deviation (ddof 0) of
//               |u| (and, here also, of each component)
//   counts      stones matched by id between the two scans; |Δ position| > threshold x Dn50,
//               Dn50 = median diameter of the later scan
//   heights     highest ball surface over each point of one grid (spacing dx, origin a multiple
//               of dx) covering every ball of every scan; difference = later − earlier, where
//               only one scan has a stone the other is the floor (default: lowest ball bottom)
//   particles   body position and velocity of each stone at every snapshot (name = id)
#include <optional>
#include <string>
#include <vector>

#include "armorflow/analysis/MeasuredData.hpp"

namespace armorflow::analysis {

struct ExtractOptions {
  std::string caseName = "simulated";
  bool probes = true;
  std::vector<double> thresholds{0.25, 0.5, 1.0};  // Dn50; empty: no counts
  double gridSpacing = 0.005;                      // m; 0: no height differences
  std::optional<double> floor;                     // m; nullopt: lowest ball bottom of all scans
  bool floorNaN = false;                           // NaN where only one scan has a stone
  bool allParticles = false;                       // every stone's series
  std::vector<std::string> particles;              // these stones' series (names = ids)
};

// Options that make the simulated records cover what `measured` holds for one case: its
// thresholds, its grid spacing (the first grid's), its particle names.
ExtractOptions optionsLike(const MeasuredData& measured, const std::string& caseName);

// Reads RUN_DIR/results.h5 (or a results.h5 path). Error(Io) if missing or unreadable,
// Error(Config) if it lacks what is needed (no complete flow step, missing datasets).
MeasuredData extractSimulated(const std::string& runDirOrFile, const ExtractOptions& options);

// Pieces of the definitions, exposed for tests.
struct SnapshotStage {
  std::string name;
  double time = 0;
  int stage = 0;
};
// Indices of the snapshots that end a flow step.
std::vector<std::size_t> flowStepEnds(const std::vector<SnapshotStage>& snapshots);
// The median as numpy computes it (mean of the two middle values for an even count).
double median(std::vector<double> v);

}  // namespace armorflow::analysis
