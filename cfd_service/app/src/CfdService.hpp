#pragma once
// The CFD service: the protocol's CFD role around armorflow::cfd::FlowSolver (docs/protocol.md).
// Receives the DEM's porosity and particle states, computes the fluid force on every particle
// (armorflow::fluid), feeds the equal and opposite momentum source to the flow, advances, and
// returns the forces and the probe samples; at the start of the one-way stage it returns the
// developed flow field.
#include <functional>
#include <memory>
#include <optional>

#include "armorflow/cfd/FlowSolver.hpp"
#include "armorflow/fluid/MomentumExchange.hpp"
#include "armorflow/fluid/ParticleForceModel.hpp"
#include "armorflow/wire/ServiceLoop.hpp"

namespace armorflow::cfd_service {

class CfdService : public wire::SolverHandler {
 public:
  wire::HelloReply hello(const wire::Hello& h) override;
  wire::SetupReply setup(const wire::RunSetup& s) override;
  void timeStep(const wire::TimeStep& t) override;
  wire::AdvanceReply advance(const wire::Advance& a, const wire::Header& h) override;
  wire::OutputReply output(const wire::OutputRequest& r) override;
  wire::CheckpointReply checkpoint(const wire::CheckpointRequest& r) override;
  void restart(const wire::RestartRequest& r) override;

 private:
  fluid::FlowField flowField() const;
  wire::ForceData couple(const wire::ParticleData& p, double dt);
  // reportSubSteps: log each new largest sub-step count (not in the pre-flow, whose requests may
  // span several stable steps by design: coupling.preflow.steps_per_request). beforeSubStep(h)
  // runs before each sub-step of h seconds.
  void step(double target, wire::AdvanceReply& r, bool reportSubSteps = true,
            const std::function<void(double)>& beforeSubStep = {});
  wire::ProbeData probes() const;

  wire::RunSetup setup_;
  std::unique_ptr<cfd::FlowSolver> solver_;
  std::unique_ptr<fluid::ParticleForceModel> forces_;
  // The obstacles' solid cells (fixed at setup): the particles' reaction goes to the open cells of
  // their stencils, not into a rigid core where the momentum equations cannot take it.
  fluid::BlockedCells blocked_;
  double interval_ = 0;
  // The particles as the pre-flow holds them (velocities zero): their drag's reaction on the
  // fluid while the flow develops (ForceSettings::heldBedDrag).
  std::optional<wire::ParticleData> held_;
  double fastestFlowStep_ = 0;  // s, the stable step at the fastest flow step (SetupReply)
  long mostSubSteps_ = 1;  // the most CFD sub-steps per Advance so far (logged when it grows)
};

}  // namespace armorflow::cfd_service
