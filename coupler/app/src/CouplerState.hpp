#pragma once
// The coupler's own part of a coupled checkpoint (docs/checkpoint.md): where the schedule stands
// and everything the coupler carries from one coupling step to the next. Together with the
// services' states it lets `armorflow resume` continue exactly as the uninterrupted run would.
// Binary, host byte order (checked by a byte-order mark), versioned; doubles bit for bit.
#include <cstdint>
#include <optional>
#include <string>

#include "armorflow/coupling/PreflowMonitor.hpp"
#include "armorflow/coupling/RunOutput.hpp"
#include "armorflow/wire/Messages.hpp"

namespace armorflow::coupler {

// The part of a flow step the schedule is in; the cursor points at what comes next.
enum class Phase : std::int32_t { PreFlow = 0, OneWay = 1, TwoWay = 2, Settle = 3, End = 4 };

struct CouplerState {
  std::uint32_t configCrc = 0;  // CRC-32 of the resolved configuration (config.yaml)
  // The agreed time steps (a resumed run must agree the same).
  double demTimeStep = 0, cfdTimeStep = 0, interval = 0;  // s
  std::int64_t substeps = 0;
  // Clock and counters.
  double time = 0;  // s
  std::uint64_t step = 0;
  double nextOutput = 0, nextCheckpoint = 0;  // s
  std::uint64_t outputIndex = 0;
  // Cursor: flow step, phase, when the phase started, coupling steps done in it.
  std::uint64_t flowStep = 0;
  Phase phase = Phase::PreFlow;
  double phaseStart = 0;  // s
  std::int64_t phaseSteps = 0;
  std::optional<coupling::PreflowMonitor::State> monitor;  // while in pre-flow
  // Values of the last replies that later steps use.
  double cfdStableTimeStep = 0, cfdResidual = 0, cfdMaxVelocity = 0;
  std::uint32_t cfdIterations = 0;
  double demStableTimeStep = 0, demKineticEnergy = 0;
  wire::Stage stage = wire::Stage::Unspecified;
  double inlet = 0;  // m/s
  // Wall-time accounting (s).
  double wallSeconds = 0, demSeconds = 0, cfdSeconds = 0, demCompute = 0, cfdCompute = 0;
  double exchangeSeconds = 0;       // beyond the solvers' compute on the critical path (Conductor)
  // Two-way requests the parallel scheme sent ahead (status.txt), over the whole run.
  std::uint64_t demRequestsSentAhead = 0, cfdRequestsSentAhead = 0;
  coupling::OutputPosition output;  // results.h5 up to here belongs to the checkpoint
  std::optional<wire::ParticleData> demState;  // the DEM's latest state (to the CFD next)
  std::optional<wire::ForceData> forces;       // forces of the previous step (parallel scheme)

  std::string serialize() const;
  // Throws Error(Io) naming `file` when the bytes are not a coupler state of this version.
  static CouplerState parse(const std::string& bytes, const std::string& file);
};

const char* phaseName(Phase p);

}  // namespace armorflow::coupler
