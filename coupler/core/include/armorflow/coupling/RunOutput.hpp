#pragma once
// The run's results: one HDF5 file (results.h5) plus an XDMF index (results.xmf) that ParaView
// opens. Layout (docs/output.md):
//   /                      attrs format="armorflow-results", format_version, run_name, config
//   /grid                  attrs origin, spacing (m), counts
//   /series/<name>         one row per coupling step: time, step, stage, inlet_velocity, ...
//   /probes/{names,position,time,velocity,pressure}
//   /snapshots/NNNNNN      external link to snapshots/NNNNNN.h5 (its root: attrs time, step,
//                          stage; groups cfd/, dem/) written at each output interval
// Every dataset carries a "unit" attribute. Crash safety (docs/output.md): no file is ever
// modified in place. Each snapshot is written once into its own file under a temporary name and
// renamed; results.h5 is copied, appended in the copy and the copy renamed over it (each fsync'ed,
// then the directory); the XDMF index likewise. A kill -9 at any moment leaves the previous
// complete results.h5 (the snapshots keep results.h5 small, so the copy is cheap).
#include <cstdint>
#include <functional>
#include <map>
#include <string>
#include <vector>

#include "armorflow/common/GridSpec.hpp"
#include "armorflow/common/NamedArray.hpp"

namespace armorflow::coupling {

struct StepRecord {
  double time = 0;             // s
  std::uint64_t step = 0;
  int stage = 0;               // 1 pre-flow, 2 one-way, 3 two-way, 4 settle
  double inletVelocity = 0;    // m/s
  double demKineticEnergy = 0; // J
  double cfdResidual = 0;      // 1, continuity
  double cfdMomentumResidual = std::numeric_limits<double>::quiet_NaN();  // 1; NaN: not reported
  double cfdIterations = 0;
  double cfdMaxVelocity = 0;   // m/s
  double wallTime = 0;         // s since the start of the run
  // s of this step: each solver's own compute (AdvanceReply.compute_seconds) and the exchange
  // beyond the critical path of the two (Conductor).
  double demComputeWallTime = 0, cfdComputeWallTime = 0, exchangeWallTime = 0;
};

// How much of results.h5 is on disk: what a checkpoint records, and what a resumed run keeps.
struct OutputPosition {
  std::uint64_t seriesRows = 0;  // rows of /series/* (= coupling steps written)
  std::uint64_t probeRows = 0;   // rows of /probes/{time,velocity,pressure}
  std::uint64_t snapshots = 0;   // /snapshots/NNNNNN, N < snapshots
};

class RunOutput {
 public:
  // A new run: creates results.h5 (replacing any) and results.xmf.
  RunOutput(std::string directory, std::string runName, const GridSpec& grid,
            const std::string& resolvedConfig);
  // A resumed run: keeps what `keep` names and removes everything written after it (series
  // and probe rows, snapshots); throws Error(Io) naming the file when less than that is there.
  RunOutput(std::string directory, const GridSpec& grid, const OutputPosition& keep);
  void setProbes(const std::vector<std::string>& names, const std::vector<Vec3>& positions);
  void addStep(const StepRecord& r);  // buffered until the next write()
  // k (m^2/s^2, modelled turbulent kinetic energy) may be empty: /probes/k is written once a
  // sample carried it (rows before that, or without it, are NaN).
  void addProbeSample(double time, const std::vector<Vec3>& velocity,
                      const std::vector<double>& pressure,
                      const std::vector<double>& k = {});  // buffered
  // Writes one snapshot (plus the buffered series) and closes the file.
  void writeSnapshot(double time, std::uint64_t step, int stage,
                     const std::vector<NamedArray>& dem, const std::vector<NamedArray>& cfd);
  // Writes the buffered series only (end of run, or before stopping on an error).
  void flush();
  const std::string& h5Path() const { return h5Path_; }
  const std::string& xdmfPath() const { return xdmfPath_; }
  std::size_t snapshotCount() const { return snapshots_.size(); }
  // Distinct array layouts among the snapshots (1 while every snapshot has the same arrays).
  std::size_t layoutCount() const { return layouts_.size(); }
  // What is on disk (the buffered rows not included: flush() first).
  OutputPosition position() const { return {seriesRows_, probeRows_, snapshots_.size()}; }

 private:
  // What results.xmf lists of a snapshot: its arrays (name in the snapshot file, shape) by kind.
  // Snapshots nearly always repeat the previous layout, so each layout is kept once and a
  // snapshot holds its time and the layout's index: the in-memory index grows by 16 bytes per
  // output interval, not by the array list (the one-hour soak, bench/soak/README.md).
  struct Layout {
    bool hasFluid = false;
    std::vector<std::pair<std::string, std::vector<std::uint64_t>>> fluidArrays;  // name, shape
    std::size_t particles = 0;
    std::vector<std::pair<std::string, std::vector<std::uint64_t>>> particleArrays;
    std::size_t balls = 0;
    std::vector<std::pair<std::string, std::vector<std::uint64_t>>> ballArrays;
    bool operator==(const Layout&) const = default;
  };
  struct SnapshotInfo {
    double time;             // s
    std::uint32_t layout;    // index into layouts_
  };
  void addSnapshot(double time, Layout layout);
  // Streams the index to results.xmf.part and renames it over results.xmf (no copy in memory).
  void writeXdmf() const;
  void writeBuffers(long fileId);
  // Copies results.h5, runs `body` on the copy (an open HDF5 file id), renames it over the file.
  void update(const std::function<void(long fileId)>& body);
  void removeTemporaries() const;
  std::string dir_, h5Path_, xdmfPath_;
  GridSpec grid_;
  std::vector<StepRecord> steps_;
  std::vector<double> probeTime_;
  std::vector<double> probeVel_, probeP_, probeK_;
  bool probeKSeen_ = false;     // some sample carried k
  bool probeKWritten_ = false;  // /probes/k exists on disk
  std::size_t probeCount_ = 0;
  std::uint64_t seriesRows_ = 0, probeRows_ = 0;
  std::vector<Layout> layouts_;
  std::vector<SnapshotInfo> snapshots_;
};

}  // namespace armorflow::coupling
