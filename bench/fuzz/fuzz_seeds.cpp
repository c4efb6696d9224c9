// Seed generator for the fuzz harnesses (docs/fuzzing.md):
//   fuzz_seeds OUTDIR [CONFIG.yaml...]
// writes OUTDIR/codec/<kind>.bin (one valid encoded message of each body kind, the array-carrying
// ones in each variant the protocol uses, in the FuzzInput.hpp layout), OUTDIR/config/ (copies of
// the given configs), and the dictionaries OUTDIR/codec.dict (array names) and OUTDIR/config.dict
// (every key segment and choice of the full run schema).
#include <filesystem>
#include <fstream>
#include <iostream>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "FuzzInput.hpp"
#include "armorflow/coupling/RunSettings.hpp"
#include "armorflow/wire/Codec.hpp"

using namespace armorflow;
using namespace armorflow::wire;
namespace fs = std::filesystem;

namespace {
const std::size_t kParticles = 3;

ParticleData particles(bool porosityOnly) {
  ParticleData p;
  const auto cells = fuzz::seedGrid().cellCount();
  p.porosity.assign(cells, 0.7);
  p.solidVelocity.assign(cells, Vec3(0.1, 0, 0));
  if (porosityOnly) return p;
  for (std::size_t i = 0; i < kParticles; ++i) {
    p.id.push_back(100 + i);
    p.position.emplace_back(0.05 + 0.1 * static_cast<double>(i), 0.15, 0.1);
    p.velocity.emplace_back(0.1, 0, 0);
    p.angularVelocity.emplace_back(0, 0, 1);
    p.volume.push_back(4.2e-6);
    p.diameter.push_back(0.02);
    p.density.push_back(2650);
  }
  return p;
}
ForceData forces() {
  ForceData f;
  for (std::size_t i = 0; i < kParticles; ++i) {
    f.id.push_back(100 + i);
    f.drag.emplace_back(0.01, 0, 0);
    f.pressureGradient.emplace_back(0.001, 0, 0);
    f.buoyancy.emplace_back(0, 0, 0.04);
    f.extension.emplace_back(0, 0, 0);
    f.total.push_back(f.drag.back() + f.pressureGradient.back() + f.buoyancy.back());
    f.torque.emplace_back(0, 0, 0);
  }
  return f;
}
FlowFieldData flow(bool withK) {
  FlowFieldData f;
  const auto cells = fuzz::seedGrid().cellCount();
  f.velocity.assign(cells, Vec3(0.3, 0, 0));
  f.pressure.assign(cells, 1.0);
  f.pressureGradient.assign(cells, Vec3(-10, 0, 0));
  f.porosity.assign(cells, 0.9);
  if (withK) {
    f.k.assign(cells, 1e-3);
    f.epsilon.assign(cells, 2e-4);
  }
  return f;
}
ProbeData probes(bool withK) {
  ProbeData p;
  p.velocity = {Vec3(0.3, 0, 0), Vec3(0.25, 0.01, 0)};
  p.pressure = {1.0, 0.5};
  if (withK) p.k = {1e-3, 2e-3};
  return p;
}

std::vector<std::pair<std::string, Body>> bodies() {
  std::vector<std::pair<std::string, Body>> b;
  b.emplace_back("hello", Hello{"armorflow", "0.1.0", Role::Dem});
  b.emplace_back("hello_reply", HelloReply{"armorflow-dem", "0.1.0", Role::Dem, {"two_way", "checkpoint"}});
  RunSetup s;
  s.grid = fuzz::seedGrid();
  s.endTime = 1.0;
  s.couplingInterval = 1e-3;
  s.maxInletVelocity = 0.5;
  s.solverConfigYaml = "scenario: particles\nparticles:\n  - {position: [0.1, 0.1, 0.02], radius: 0.02}\n";
  s.forceConfigYaml = "drag: {law: di_felice}\n";
  s.runId = "seed";
  b.emplace_back("run_setup", s);
  SetupReply sr;
  sr.stableTimeStep = 1e-4;
  sr.particleCount = kParticles;
  sr.cellCount = fuzz::seedGrid().cellCount();
  sr.minParticleDiameter = 0.02;
  sr.minParticleDensity = 2650;
  sr.probeNames = {"a", "b"};
  sr.probePositions = {Vec3(0.1, 0.1, 0.1), Vec3(0.2, 0.1, 0.1)};
  b.emplace_back("setup_reply", sr);
  b.emplace_back("time_step", TimeStep{1e-4, 1e-3, 1e-3, 10});
  b.emplace_back("ack", Ack{});
  b.emplace_back("advance_preflow",
                 Advance{Stage::PreFlow, 0.1, 0.3, true, particles(true), {}, {}, {}, {}, {}});
  b.emplace_back("advance_cfd",
                 Advance{Stage::TwoWay, 0.2, 0.3, false, particles(false), {}, {}, {}, {}, {}});
  b.emplace_back("advance_dem_forces",
                 Advance{Stage::TwoWay, 0.2, 0.3, false, {}, forces(), {}, {}, {}, {}});
  b.emplace_back("advance_dem_flow",
                 Advance{Stage::OneWay, 0.2, 0.3, true, {}, {}, flow(true), {}, {}, {}});
  AdvanceReply dem;
  dem.stage = Stage::TwoWay;
  dem.reachedTime = 0.2;
  dem.stableTimeStep = 1e-4;
  dem.kineticEnergy = 1e-6;
  dem.particles = particles(false);
  b.emplace_back("advance_reply_dem", dem);
  AdvanceReply cfd;
  cfd.stage = Stage::TwoWay;
  cfd.reachedTime = 0.2;
  cfd.iterations = 12;
  cfd.residual = 1e-5;
  cfd.maxVelocity = 0.4;
  cfd.stableTimeStep = 1e-3;
  cfd.forces = forces();
  cfd.probes = probes(true);
  b.emplace_back("advance_reply_cfd", cfd);
  AdvanceReply pre = cfd;
  pre.stage = Stage::PreFlow;
  pre.forces.reset();
  pre.flow = flow(false);
  pre.probes = probes(false);
  b.emplace_back("advance_reply_cfd_flow", pre);
  b.emplace_back("output_request", OutputRequest{3});
  OutputReply o;
  o.index = 3;
  const std::uint64_t cells = fuzz::seedGrid().cellCount();
  o.arrays.push_back({"id", "1", "particle", {kParticles}, {}, {100, 101, 102}});
  o.arrays.push_back({"position", "m", "particle", {kParticles, 3}, std::vector<double>(9, 0.1), {}});
  o.arrays.push_back({"orientation", "1", "particle", {kParticles, 4}, std::vector<double>(12, 0.5), {}});
  o.arrays.push_back({"porosity", "1", "cell", {cells}, std::vector<double>(cells, 0.8), {}});
  o.arrays.push_back({"velocity", "m/s", "cell", {cells, 3}, std::vector<double>(3 * cells, 0.2), {}});
  b.emplace_back("output_reply", o);
  b.emplace_back("checkpoint_request", CheckpointRequest{"t0.5"});
  b.emplace_back("checkpoint_reply", CheckpointReply{"t0.5", "armorflow-dem-state-1", {1, 2, 3, 4, 5}});
  b.emplace_back("restart_request", RestartRequest{"t0.5", {1, 2, 3, 4, 5}});
  b.emplace_back("heartbeat", Heartbeat{0.75});
  b.emplace_back("shutdown", Shutdown{"run complete"});
  b.emplace_back("error", ErrorMsg{6, "non-finite value in 'porosity'", "cfd_service"});
  return b;
}

void write(const fs::path& p, const std::string& bytes) {
  std::ofstream out(p, std::ios::binary);
  out << bytes;
  if (!out) throw std::runtime_error("cannot write " + p.string());
}
std::string quoted(const std::string& s) {
  std::string q = "\"";
  for (char c : s) q += (c == '"' || c == '\\') ? std::string("\\") + c : std::string(1, c);
  return q + "\"";
}
}  // namespace

int main(int argc, char** argv) {
  if (argc < 2) {
    std::cerr << "usage: fuzz_seeds OUTDIR [CONFIG.yaml...]\n";
    return 1;
  }
  const fs::path out = argv[1];
  fs::create_directories(out / "codec");
  fs::create_directories(out / "config");
  std::size_t n = 0;
  std::set<std::string> arrayNames;
  for (auto& [name, body] : bodies()) {
    Message m;
    m.header.step = 4;
    m.header.time = 0.125;
    m.header.sender = Role::Coupler;
    m.header.sequence = 2;
    m.body = body;
    auto frames = encode(m);
    std::vector<std::string> parts;
    for (auto& f : frames) parts.emplace_back(static_cast<const char*>(f.data()), f.size());
    // Check that the seed is valid for the decoder in the grid-aware context.
    DecodeContext ctx;
    ctx.grid = fuzz::seedGrid();
    (void)decode(frames, ctx);
    write(out / "codec" / (name + ".bin"), fuzz::joinFrames(fuzz::kKnowsGrid, parts));
    ++n;
    if (name == "advance_reply_dem") {  // as the coupler decodes the DEM's state
      write(out / "codec" / (name + "_kept.bin"),
            fuzz::joinFrames(fuzz::kKnowsGrid | fuzz::kKeepParticleFrames, parts));
      ++n;
    }
  }
  for (const char* a : {"porosity", "solid_velocity", "particle_id", "particle_position",
                        "particle_velocity", "particle_angular_velocity", "particle_volume",
                        "particle_diameter", "particle_density", "force_id", "force_total",
                        "force_drag", "force_pressure_gradient", "force_buoyancy",
                        "force_extension", "force_torque", "flow_velocity", "flow_pressure",
                        "flow_pressure_gradient", "flow_porosity", "flow_k", "probe_velocity",
                        "probe_pressure", "probe_k", "state", "out:", "cell", "particle", "ball",
                        "probe"})
    arrayNames.insert(a);
  {
    std::ofstream d(out / "codec.dict");
    for (const auto& a : arrayNames) d << quoted(a) << "\n";
  }
  std::set<std::string> words;
  for (const auto& solver : {"armorflow", "external"}) {
    const config::Schema s = coupling::runSchema(solver);
    for (const auto& k : s.keys()) {
      std::istringstream parts(k.key);
      for (std::string w; std::getline(parts, w, '.');) words.insert(w + ":");
      words.insert(k.key + "=");
      for (const auto& c : k.choices) words.insert(c);
      if (k.item)
        for (const auto& f : k.item->keys()) words.insert(f.key + ":");
    }
  }
  {
    std::ofstream d(out / "config.dict");
    for (const auto& w : words) d << quoted(w) << "\n";
  }
  std::size_t configs = 0;
  for (int i = 2; i < argc; ++i) {
    fs::copy_file(argv[i], out / "config" / fs::path(argv[i]).filename(),
                  fs::copy_options::overwrite_existing);
    ++configs;
  }
  std::cout << "fuzz_seeds: " << n << " messages, " << configs << " configs, " << arrayNames.size()
            << " + " << words.size() << " dictionary words in " << out.string() << "\n";
  return 0;
}
