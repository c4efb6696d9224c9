#pragma once
// Plain C++ forms of the protocol messages (proto/armorflow/v1/coupling.proto). Services and the
// coupler work with these; protobuf stays inside the codec. Units SI as in the .proto file.
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <variant>
#include <vector>

#include "armorflow/common/GridSpec.hpp"
#include "armorflow/common/NamedArray.hpp"

namespace armorflow::wire {

inline constexpr std::uint32_t kProtocolVersion = 1;

enum class Role { Unspecified = 0, Coupler = 1, Dem = 2, Cfd = 3 };
enum class Stage { Unspecified = 0, PreFlow = 1, OneWay = 2, TwoWay = 3, Settle = 4 };
const char* roleName(Role r);
const char* stageName(Stage s);

struct Header {
  std::uint32_t protocolVersion = kProtocolVersion;
  std::uint64_t step = 0;
  double time = 0.0;  // s
  Role sender = Role::Unspecified;
  std::uint64_t sequence = 0;
};

// Porosity and particle states, DEM -> CFD. Per cell: porosity, solidVelocity. Per particle
// (body): id, position (centre of mass, m), velocity (m/s), angularVelocity (rad/s), volume (m^3),
// diameter (volume-equivalent, m), density (kg/m^3).
struct ParticleData {
  std::vector<double> porosity;
  std::vector<Vec3> solidVelocity;
  std::vector<std::uint64_t> id;
  std::vector<Vec3> position, velocity, angularVelocity;
  std::vector<double> volume, diameter, density;
  std::size_t size() const { return id.size(); }
};

namespace detail {
struct FrameSet;  // Codec.cpp: the arrays' descriptions and their ZeroMQ frames
}
// A ParticleData as the frames it arrived in, checked as a decoded ParticleData is (shapes,
// NaN/Inf naming the cell or particle, porosity in [0, 1], positive volume, diameter and
// density) but not copied out: the coupler forwards the DEM's state to the CFD in these frames
// (DecodeContext::keepParticleFrames), and the CFD receives the very bytes the DEM sent.
// Immutable; a copy shares the frames (ZeroMQ's reference-counted buffers).
class ParticleFrames {
 public:
  explicit ParticleFrames(std::shared_ptr<const detail::FrameSet> frames);
  std::size_t size() const;                               // particles (rows of particle_id)
  std::size_t cellCount() const;                          // rows of porosity
  ParticleData toData() const;                            // a copy of the arrays (for a checkpoint)
  static ParticleFrames fromData(const ParticleData& p);  // (from a checkpoint)
  const detail::FrameSet& frameSet() const { return *frames_; }

 private:
  std::shared_ptr<const detail::FrameSet> frames_;
};

// Per-particle fluid force with its parts, CFD -> DEM (N; torque N m about the centre of mass).
// total = drag + pressureGradient + buoyancy + extension.
struct ForceData {
  std::vector<std::uint64_t> id;
  std::vector<Vec3> total, drag, pressureGradient, buoyancy, extension, torque;
  std::size_t size() const { return id.size(); }
};

// The flow field on the CFD grid for the frozen-flow stage (cell-centred): velocity (m/s),
// dynamic pressure (Pa), its gradient (Pa/m), porosity (1), turbulent kinetic energy (m^2/s^2,
// may be empty).
struct FlowFieldData {
  std::vector<Vec3> velocity;
  std::vector<double> pressure;
  std::vector<Vec3> pressureGradient;
  std::vector<double> porosity;
  std::vector<double> k;        // m^2/s^2, may be empty
  std::vector<double> epsilon;  // m^2/s^3, may be empty (k-epsilon CFDs send it)
};

// Probe samples from the CFD: velocity (m/s), pressure (Pa), in SetupReply's probe order.
struct ProbeData {
  std::vector<Vec3> velocity;
  std::vector<double> pressure;
  std::vector<double> k;  // may be empty
};

using armorflow::NamedArray;  // output arrays (armorflow/common/NamedArray.hpp)

struct Hello {
  std::string couplerName, couplerVersion;
  Role expectedRole = Role::Unspecified;
};
struct HelloReply {
  std::string solverName, solverVersion;
  Role role = Role::Unspecified;
  std::vector<std::string> capabilities;
};
struct RunSetup {
  GridSpec grid;
  double startTime = 0, endTime = 0, couplingInterval = 0, maxInletVelocity = 0;
  std::string solverConfigYaml, forceConfigYaml;
  Vec3 gravity{0, 0, -9.81};
  double fluidDensity = 1000.0, fluidViscosity = 1.0e-3;
  std::string runId;
  // s; 0 (the wire's value when the field is absent): the service keeps its own interval.
  double heartbeatInterval = 0;
};
struct SetupReply {
  double stableTimeStep = 0;
  std::uint64_t particleCount = 0, cellCount = 0;
  double minParticleDiameter = 0, minParticleDensity = 0;
  std::vector<std::string> probeNames;
  std::vector<Vec3> probePositions;
};
struct TimeStep {
  double demTimeStep = 0, cfdTimeStep = 0, couplingInterval = 0;
  std::uint32_t demSubsteps = 1;
};
struct Ack {};
struct Advance {
  Stage stage = Stage::Unspecified;
  double targetTime = 0;
  double inletVelocity = 0;
  bool newStage = false;
  std::optional<ParticleData> particles;  // to the CFD (pre-flow: porosity only)
  std::optional<ForceData> forces;        // to the DEM, two-way
  std::optional<FlowFieldData> flow;      // to the DEM, one-way
  std::optional<double> loadFactor;       // to the DEM, one-way: loads x this (absent = 1)
  // To the DEM, one-way and settle: whether its reply carries its state (absent = true).
  std::optional<bool> wantState;
  // To the CFD instead of `particles`: the DEM's state forwarded in its own frames (the same
  // bytes on the wire as `particles`; both set is an internal error).
  std::optional<ParticleFrames> particleFrames;
};
struct AdvanceReply {
  Stage stage = Stage::Unspecified;
  double reachedTime = 0;
  std::uint32_t iterations = 0;
  double residual = 0, maxVelocity = 0, stableTimeStep = 0, kineticEnergy = 0;
  double computeSeconds = 0;  // s of wall time spent computing
  std::optional<double> momentumResidual;  // CFD: normalised, last outer iteration (absent: none)
  std::uint64_t warnings = 0;
  std::optional<ParticleData> particles;  // from the DEM
  std::optional<ForceData> forces;        // from the CFD (two-way)
  std::optional<FlowFieldData> flow;      // from the CFD at the end of pre-flow (for one-way)
  std::optional<ProbeData> probes;        // from the CFD
  // From the DEM, decoded with DecodeContext::keepParticleFrames: its state kept in its frames
  // (then `particles` stays empty).
  std::optional<ParticleFrames> particleFrames;
};
struct OutputRequest {
  std::uint64_t index = 0;
};
struct OutputReply {
  std::uint64_t index = 0;
  std::vector<NamedArray> arrays;
};
struct CheckpointRequest {
  std::string tag;
};
struct CheckpointReply {
  std::string tag, format;
  std::vector<std::uint8_t> state;
};
struct RestartRequest {
  std::string tag;
  std::vector<std::uint8_t> state;
};
struct Heartbeat {
  double busySeconds = 0;
};
struct Shutdown {
  std::string reason;
};
struct ErrorMsg {
  std::uint32_t code = 0;
  std::string text, origin;
};

using Body = std::variant<Hello, HelloReply, RunSetup, SetupReply, TimeStep, Ack, Advance,
                          AdvanceReply, OutputRequest, OutputReply, CheckpointRequest,
                          CheckpointReply, RestartRequest, Heartbeat, Shutdown, ErrorMsg>;

struct Message {
  Header header;
  Body body;
};

// "Hello", "AdvanceReply", ... for messages naming what was expected and what arrived.
const char* kindName(const Body& body);
template <class T>
bool holds(const Message& m) {
  return std::holds_alternative<T>(m.body);
}

}  // namespace armorflow::wire
