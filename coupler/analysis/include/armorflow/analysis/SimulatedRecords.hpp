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

// The scanned area of the bed: the lattice x0 + i dx, y0 + j dx (i < nx, j < ny) on which every
// point has data, as a laser scan of the whole reach: where a scan has no stone it sees the
// floor, so a point that no stone covers in either scan is 0, not NaN.
struct ScanRegion {
  double x0 = 0, y0 = 0;  // m
  std::size_t nx = 0, ny = 0;
};

struct ExtractOptions {
  std::string caseName = "simulated";
  bool probes = true;
  std::vector<double> thresholds{0.25, 0.5, 1.0};  // Dn50; empty: no counts
  double gridSpacing = 0.005;                      // m; 0: no height differences
  std::optional<ScanRegion> region;                // unset: the grid of flume_report.py (above)
  std::optional<double> floor;                     // m; nullopt: lowest ball bottom of all scans
  bool floorNaN = false;                           // NaN where only one scan has a stone (not
                                                   // with a region)
  bool allParticles = false;                       // every stone's series
  std::vector<std::string> particles;              // these stones' series (names = ids)
};

// The region [x0, x1] x [y0, y1] (m) on the lattice of spacing dx whose origin is a multiple of
// dx (as the grid of flume_report.py): from floor(x0/dx) dx to ceil(x1/dx) dx.
ScanRegion scanRegion(double x0, double y0, double x1, double y1, double dx);

// Options that make the simulated records cover what `measured` holds for one case: its
// thresholds, its grid spacing (the first grid's) and, as the scan region, the lattice covering
// all its grids (so that every measured point has a simulated value however far the stones of a
// run move), its particle names.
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
