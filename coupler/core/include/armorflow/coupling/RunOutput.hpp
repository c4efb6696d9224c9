#pragma once
// The run's results: one HDF5 file (results.h5) plus an XDMF index (results.xmf) that ParaView
// opens. Layout (docs/output.md):
//   /                      attrs format="armorflow-results", format_version, run_name, config
//   /grid                  attrs origin, spacing (m), counts
//   /series/<name>         one row per coupling step: time, step, stage, inlet_velocity, ...
//   /probes/{names,position,time,velocity,pressure}
//   /snapshots/NNNNNN/{cfd,dem}/<array>   at each output interval; attrs time, step, stage
// Every dataset carries a "unit" attribute. Crash safety: the file is opened, appended, flushed
// and closed at each output interval, so whatever was written before a crash or kill stays
// readable; the XDMF file is replaced atomically (write to a temporary file, then rename).
#include <cstdint>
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
  double cfdResidual = 0;      // 1
  double cfdIterations = 0;
  double cfdMaxVelocity = 0;   // m/s
  double wallTime = 0;         // s since the start of the run
};

class RunOutput {
 public:
  RunOutput(std::string directory, std::string runName, const GridSpec& grid,
            const std::string& resolvedConfig);
  void setProbes(const std::vector<std::string>& names, const std::vector<Vec3>& positions);
  void addStep(const StepRecord& r);  // buffered until the next write()
  void addProbeSample(double time, const std::vector<Vec3>& velocity,
                      const std::vector<double>& pressure);  // buffered
  // Writes one snapshot (plus the buffered series) and closes the file.
  void writeSnapshot(double time, std::uint64_t step, int stage,
                     const std::vector<NamedArray>& dem, const std::vector<NamedArray>& cfd);
  // Writes the buffered series only (end of run, or before stopping on an error).
  void flush();
  const std::string& h5Path() const { return h5Path_; }
  const std::string& xdmfPath() const { return xdmfPath_; }
  std::size_t snapshotCount() const { return snapshots_.size(); }

 private:
  struct SnapshotInfo {
    std::string group;
    double time;
    bool hasFluid;
    std::vector<std::pair<std::string, std::vector<std::uint64_t>>> fluidArrays;  // name, shape
    std::size_t particles = 0;
    std::vector<std::pair<std::string, std::vector<std::uint64_t>>> particleArrays;
    std::size_t balls = 0;
    std::vector<std::pair<std::string, std::vector<std::uint64_t>>> ballArrays;
  };
  void writeXdmf() const;
  void writeBuffers(long fileId);
  std::string dir_, h5Path_, xdmfPath_;
  GridSpec grid_;
  std::vector<StepRecord> steps_;
  std::vector<double> probeTime_;
  std::vector<double> probeVel_, probeP_;
  std::size_t probeCount_ = 0;
  std::vector<SnapshotInfo> snapshots_;
};

}  // namespace armorflow::coupling
