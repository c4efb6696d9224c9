#pragma once
// The DEM service: the protocol's DEM role around armorflow::dem::DemModel (see
// docs/protocol.md). Receives fluid forces (two-way) or the frozen flow field (one-way), advances
// the agreed number of sub-steps, returns porosity on the CFD grid and the particle states.
#include <memory>
#include <optional>

#include "armorflow/dem/DemModel.hpp"
#include "armorflow/dem/Porosity.hpp"
#include "armorflow/fluid/ParticleForceModel.hpp"
#include "armorflow/wire/ServiceLoop.hpp"

namespace armorflow::dem_service {

class DemService : public wire::SolverHandler {
 public:
  wire::HelloReply hello(const wire::Hello& h) override;
  wire::SetupReply setup(const wire::RunSetup& s) override;
  void timeStep(const wire::TimeStep& t) override;
  wire::AdvanceReply advance(const wire::Advance& a, const wire::Header& h) override;
  wire::OutputReply output(const wire::OutputRequest& r) override;
  wire::CheckpointReply checkpoint(const wire::CheckpointRequest& r) override;
  void restart(const wire::RestartRequest& r) override;

 private:
  wire::ParticleData state() const;
  void applyForces(const wire::ForceData& f);
  void applyFrozenFlow(double loadFactor);  // loads of the frozen flow x loadFactor (the ramp)
  long substepsTo(double target) const;
  double kineticEnergy() const;
  void readInjection();
  void injectNan(wire::ParticleData& p);

  struct NanInjection {  // test hook ARMORFLOW_INJECT_NAN
    std::string field;
    std::size_t index = 0;
    double time = 0;
    bool done = false;
  };
  std::optional<NanInjection> injection_;

  wire::RunSetup setup_;
  std::unique_ptr<dem::DemModel> model_;
  dem::PorositySettings porosity_;
  std::vector<double> ownedVolume_;
  std::unique_ptr<fluid::ParticleForceModel> forces_;  // frozen-flow stage
  std::optional<fluid::FlowField> frozen_;
  std::vector<dem::ExternalLoad> loads_;
  double couplingInterval_ = 0;
};

}  // namespace armorflow::dem_service
