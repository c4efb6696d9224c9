// Codec: every message round-trips; every malformed input is refused with a message that names
// the peer and what is wrong; a NaN is reported with its particle id or cell and the time.
#include <gtest/gtest.h>

#include <limits>

#include <cmath>
#include <cstring>
#include <functional>

#include "armorflow/common/Error.hpp"
#include "armorflow/v1/coupling.pb.h"
#include "armorflow/wire/Codec.hpp"

using namespace armorflow;
using namespace armorflow::wire;

namespace {
GridSpec grid() {
  GridSpec g;
  g.counts = {4, 3, 2};
  g.spacing = Vec3(0.1, 0.1, 0.1);
  return g;
}
ParticleData particles(std::size_t n) {
  ParticleData p;
  const auto cells = grid().cellCount();
  p.porosity.assign(cells, 0.7);
  p.solidVelocity.assign(cells, Vec3(0.1, 0, 0));
  for (std::size_t i = 0; i < n; ++i) {
    p.id.push_back(100 + i);
    p.position.emplace_back(0.01 * static_cast<double>(i), 0.2, 0.1);
    p.velocity.emplace_back(1, 2, 3);
    p.angularVelocity.emplace_back(0, 0, 1);
    p.volume.push_back(1e-3);
    p.diameter.push_back(0.12);
    p.density.push_back(2650);
  }
  return p;
}
Message roundTrip(const Message& m, DecodeContext ctx = {}) {
  auto frames = encode(m);
  return decode(frames, ctx);
}
std::string decodeError(std::vector<zmq::message_t>& frames, DecodeContext ctx = {}) {
  try {
    decode(frames, ctx);
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}
}  // namespace

TEST(Codec, AdvanceWithParticlesRoundTripsExactly) {
  Message m;
  m.header.step = 7;
  m.header.time = 1.25;
  m.header.sequence = 3;
  m.body = Advance{Stage::TwoWay, 1.5,          1.7,          false,        particles(5),
                   std::nullopt,  std::nullopt, std::nullopt, std::nullopt, std::nullopt};
  DecodeContext ctx;
  ctx.grid = grid();
  const Message r = roundTrip(m, ctx);
  EXPECT_EQ(r.header.step, 7u);
  EXPECT_EQ(r.header.time, 1.25);
  EXPECT_EQ(r.header.protocolVersion, kProtocolVersion);
  const auto& a = std::get<Advance>(r.body);
  EXPECT_EQ(a.stage, Stage::TwoWay);
  EXPECT_EQ(a.inletVelocity, 1.7);
  ASSERT_TRUE(a.particles);
  EXPECT_EQ(a.particles->id, particles(5).id);
  EXPECT_EQ(a.particles->position[3], particles(5).position[3]);
  EXPECT_EQ(a.particles->porosity.size(), grid().cellCount());
  EXPECT_FALSE(a.forces);
}

// Advance.load_factor (proto3 optional): set travels exactly, unset stays unset (the DEM reads 1).
TEST(Codec, AdvanceLoadFactorTravelsOnlyWhenSet) {
  Message m;
  m.body = Advance{Stage::OneWay, 0.5,          1.0, false,        std::nullopt,
                   std::nullopt,  std::nullopt, 0.3, std::nullopt, std::nullopt};
  const Message a = roundTrip(m);
  ASSERT_TRUE(std::get<Advance>(a.body).loadFactor);
  EXPECT_EQ(*std::get<Advance>(a.body).loadFactor, 0.3);
  m.body = Advance{Stage::OneWay, 0.5,          1.0, false,        std::nullopt,
                   std::nullopt,  std::nullopt, 0.0, std::nullopt, std::nullopt};
  const Message z = roundTrip(m);  // 0 is a value, not "absent"
  ASSERT_TRUE(std::get<Advance>(z.body).loadFactor);
  EXPECT_EQ(*std::get<Advance>(z.body).loadFactor, 0.0);
  m.body = Advance{Stage::OneWay, 0.5,          1.0,          false,        std::nullopt,
                   std::nullopt,  std::nullopt, std::nullopt, std::nullopt, std::nullopt};
  EXPECT_FALSE(std::get<Advance>(roundTrip(m).body).loadFactor);
}

// Advance.want_state (proto3 optional): false travels as false (not as "absent", which means
// true), true as true, unset stays unset.
TEST(Codec, AdvanceWantStateTravelsOnlyWhenSet) {
  Message m;
  for (const bool want : {false, true}) {
    m.body = Advance{Stage::Settle, 0.5,          0.0,          false, std::nullopt,
                     std::nullopt,  std::nullopt, std::nullopt, want,  std::nullopt};
    const auto w = std::get<Advance>(roundTrip(m).body).wantState;
    ASSERT_TRUE(w) << want;
    EXPECT_EQ(*w, want);
  }
  m.body = Advance{Stage::Settle, 0.5,          0.0,          false,        std::nullopt,
                   std::nullopt,  std::nullopt, std::nullopt, std::nullopt, std::nullopt};
  EXPECT_FALSE(std::get<Advance>(roundTrip(m).body).wantState);
}

// The developed flow of the one-way stage: k and epsilon are optional cell arrays, exact when
// sent, empty when not.
TEST(Codec, FrozenFlowCarriesOptionalKAndEpsilon) {
  const std::size_t n = grid().cellCount();
  FlowFieldData f;
  f.velocity.assign(n, Vec3(1.1, 0, -0.1));
  f.pressure.assign(n, 12.5);
  f.pressureGradient.assign(n, Vec3(-3, 0, 0));
  f.porosity.assign(n, 0.45);
  f.k.assign(n, 0.0123);
  for (std::size_t i = 0; i < n; ++i) f.epsilon.push_back(1e-3 * static_cast<double>(i + 1));
  Message m;
  AdvanceReply r;
  r.stage = Stage::OneWay;
  r.flow = f;
  m.body = r;
  DecodeContext ctx;
  ctx.grid = grid();
  const auto back = std::get<AdvanceReply>(roundTrip(m, ctx).body);
  ASSERT_TRUE(back.flow);
  EXPECT_EQ(back.flow->k, f.k);
  EXPECT_EQ(back.flow->epsilon, f.epsilon);
  EXPECT_EQ(back.flow->porosity, f.porosity);
  f.k.clear();
  f.epsilon.clear();
  std::get<AdvanceReply>(m.body).flow = f;
  const auto bare = std::get<AdvanceReply>(roundTrip(m, ctx).body);
  EXPECT_TRUE(bare.flow->k.empty());
  EXPECT_TRUE(bare.flow->epsilon.empty());
}

TEST(Codec, AdvanceReplyCarriesAnOptionalMomentumResidual) {
  // Present: the value; absent (a solver without one, or a step without a CFD solve): absent;
  // non-finite: refused with the peer and the time, like the continuity residual.
  Message m;
  AdvanceReply r;
  r.stage = Stage::TwoWay;
  r.residual = 3.5e-7;
  r.momentumResidual = 2.25e-6;
  m.body = r;
  DecodeContext ctx;
  ctx.grid = grid();
  ctx.peer = "cfd_service";
  const auto back = std::get<AdvanceReply>(roundTrip(m, ctx).body);
  ASSERT_TRUE(back.momentumResidual);
  EXPECT_EQ(*back.momentumResidual, 2.25e-6);
  EXPECT_EQ(back.residual, 3.5e-7);
  std::get<AdvanceReply>(m.body).momentumResidual.reset();
  EXPECT_FALSE(std::get<AdvanceReply>(roundTrip(m, ctx).body).momentumResidual);
  std::get<AdvanceReply>(m.body).momentumResidual = std::numeric_limits<double>::infinity();
  try {
    roundTrip(m, ctx);
    FAIL() << "a non-finite momentum residual was accepted";
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), ExitCode::Numerical);
    EXPECT_NE(std::string(e.what()).find("non-finite residual"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("cfd_service"), std::string::npos) << e.what();
  }
}

TEST(Codec, LargeArraysTravelAsRawFramesWithoutPerElementOverhead) {
  Message m;
  m.body = AdvanceReply{};
  auto& r = std::get<AdvanceReply>(m.body);
  ForceData f;
  const std::size_t n = 10000;
  for (std::size_t i = 0; i < n; ++i) f.id.push_back(i);
  f.total = f.drag = f.pressureGradient = f.buoyancy = f.extension = f.torque =
      std::vector<Vec3>(n, Vec3(1, 2, 3));
  r.forces = f;
  auto frames = encode(m);
  std::size_t payload = 0;
  for (std::size_t i = 1; i < frames.size(); ++i) payload += frames[i].size();
  // 6 vector arrays * 3 doubles + 1 id array: exactly the bytes of the values.
  EXPECT_EQ(payload, n * 8 * (6 * 3 + 1));
  EXPECT_LT(frames[0].size(), 600u);  // the envelope only describes the arrays
  const Message back = decode(frames, {});
  EXPECT_EQ(std::get<AdvanceReply>(back.body).forces->torque[n - 1], Vec3(1, 2, 3));
}

TEST(Codec, EveryBodyKindRoundTrips) {
  std::vector<Body> bodies = {
      Hello{"armorflow", "0.1", Role::Dem},
      HelloReply{"dem", "1", Role::Dem, {"two_way", "checkpoint"}},
      RunSetup{},
      SetupReply{1e-4, 10, 24, 0.05, 2300, {"030-080"}, {Vec3(1, 2, 3)}},
      TimeStep{1e-5, 1e-3, 1e-3, 100},
      Ack{},
      OutputRequest{3},
      CheckpointRequest{"ckpt"},
      CheckpointReply{"ckpt", "dem-v1", {1, 2, 3}},
      RestartRequest{"ckpt", {9, 8}},
      Heartbeat{0.5},
      Shutdown{"done"},
      ErrorMsg{6, "NaN", "dem_service"}};
  std::get<RunSetup>(bodies[2]).grid = grid();
  for (const auto& b : bodies) {
    Message m;
    m.body = b;
    const Message r = roundTrip(m);
    EXPECT_EQ(r.body.index(), b.index()) << kindName(b);
  }
  Message m;
  m.body = SetupReply{1e-4, 10, 24, 0.05, 2300, {"030-080"}, {Vec3(1, 2, 3)}};
  EXPECT_EQ(std::get<SetupReply>(roundTrip(m).body).probePositions[0], Vec3(1, 2, 3));
  m.body = CheckpointReply{"t", "f", {1, 2, 3}};
  EXPECT_EQ(std::get<CheckpointReply>(roundTrip(m).body).state, (std::vector<std::uint8_t>{1, 2, 3}));
  OutputReply o;
  o.arrays.push_back({"porosity", "1", "cell", {24}, std::vector<double>(24, 0.5), {}});
  o.arrays.push_back({"id", "1", "particle", {2}, {}, {5, 6}});
  o.arrays.push_back({"velocity", "m/s", "particle", {2, 3}, {1, 2, 3, 4, 5, 6}, {}});
  m.body = o;
  const auto back = std::get<OutputReply>(roundTrip(m).body);
  ASSERT_EQ(back.arrays.size(), 3u);
  EXPECT_EQ(back.arrays[1].ids, (std::vector<std::uint64_t>{5, 6}));
  EXPECT_EQ(back.arrays[2].shape, (std::vector<std::uint64_t>{2, 3}));
  EXPECT_EQ(back.arrays[2].unit, "m/s");
}

TEST(Codec, GarbageIsRefusedNamingThePeer) {
  std::vector<zmq::message_t> frames;
  frames.emplace_back(std::string("\xff\xff\xff garbage bytes"));
  DecodeContext ctx;
  ctx.peer = "cfd_service (ipc://x)";
  const std::string e = decodeError(frames, ctx);
  EXPECT_NE(e.find("malformed message from cfd_service (ipc://x)"), std::string::npos) << e;
}

TEST(Codec, VersionMismatchNamesBothVersions) {
  armorflow::v1::Envelope env;
  env.mutable_header()->set_protocol_version(99);
  env.mutable_heartbeat();
  std::string s;
  env.SerializeToString(&s);
  std::vector<zmq::message_t> frames;
  frames.emplace_back(s.data(), s.size());
  DecodeContext ctx;
  ctx.peer = "dem_service";
  const std::string e = decodeError(frames, ctx);
  EXPECT_NE(e.find("speaks version 99"), std::string::npos) << e;
  EXPECT_NE(e.find("this program speaks version 1"), std::string::npos) << e;
}

TEST(Codec, ShapeSizeAndFrameErrorsAreRefused) {
  Message m;
  m.body = Advance{
      Stage::TwoWay, 1,           1, false, particles(3), std::nullopt, std::nullopt, std::nullopt,
      std::nullopt,  std::nullopt};
  {
    auto frames = encode(m);
    frames.pop_back();  // one described frame missing
    EXPECT_NE(decodeError(frames).find("refers to frame"), std::string::npos);
  }
  {
    auto frames = encode(m);
    frames.emplace_back(std::string("extra"));
    EXPECT_NE(decodeError(frames).find("not described"), std::string::npos);
  }
  {
    auto frames = encode(m);
    frames[3] = zmq::message_t(std::string("short"));  // particle_id frame with a wrong size
    EXPECT_NE(decodeError(frames).find("bytes"), std::string::npos);
  }
  {
    DecodeContext ctx;
    GridSpec other = grid();
    other.counts = {5, 5, 5};
    ctx.grid = other;
    auto frames = encode(m);
    EXPECT_NE(decodeError(frames, ctx).find("rows, expected 125"), std::string::npos);
  }
}

TEST(Codec, NaNIsReportedWithParticleIdOrCellAndTime) {
  auto p = particles(4);
  p.velocity[2].y() = std::nan("");
  Message m;
  m.header.time = 12.5;
  AdvanceReply reply;
  reply.stage = Stage::TwoWay;
  reply.reachedTime = 12.5;
  reply.particles = p;
  m.body = reply;
  {
    auto frames = encode(m);
    try {
      decode(frames, {});
      FAIL();
    } catch (const Error& e) {
      EXPECT_EQ(e.code(), ExitCode::Numerical);
      const std::string s = e.what();
      EXPECT_NE(s.find("particle_velocity"), std::string::npos) << s;
      EXPECT_NE(s.find("particle id 102"), std::string::npos) << s;
      EXPECT_NE(s.find("t = 12.5 s"), std::string::npos) << s;
    }
  }
  p = particles(4);
  p.porosity[grid().index(2, 1, 1)] = INFINITY;
  std::get<AdvanceReply>(m.body).particles = p;
  DecodeContext ctx;
  ctx.grid = grid();
  auto frames = encode(m);
  try {
    decode(frames, ctx);
    FAIL();
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), ExitCode::Numerical);
    EXPECT_NE(std::string(e.what()).find("cell (2, 1, 1)"), std::string::npos) << e.what();
  }
}

TEST(Codec, PhysicallyInvalidValuesAreRefused) {
  auto p = particles(2);
  p.porosity[0] = 1.5;
  Message m;
  m.body =
      Advance{Stage::TwoWay, 1,           1, false, p, std::nullopt, std::nullopt, std::nullopt,
              std::nullopt,  std::nullopt};
  auto frames = encode(m);
  EXPECT_NE(decodeError(frames).find("expected a value in [0, 1]"), std::string::npos);
  p = particles(2);
  p.volume[1] = -1;
  std::get<Advance>(m.body).particles = p;
  frames = encode(m);
  EXPECT_NE(decodeError(frames).find("particle id 101"), std::string::npos);
  for (double bad : {-0.1, 1.5, std::nan("")}) {
    m.body =
        Advance{Stage::OneWay, 1,           1, false, std::nullopt, std::nullopt, std::nullopt, bad,
                std::nullopt,  std::nullopt};
    frames = encode(m);
    const std::string e = decodeError(frames);
    EXPECT_NE(e.find("Advance load_factor is"), std::string::npos) << bad << ": " << e;
    EXPECT_NE(e.find("expected a value in [0, 1]"), std::string::npos) << bad << ": " << e;
  }
  for (double bad : {-0.25, std::nan(""), HUGE_VAL}) {
    RunSetup setup;
    setup.heartbeatInterval = bad;
    m.body = setup;
    frames = encode(m);
    const std::string e = decodeError(frames);
    EXPECT_NE(e.find("RunSetup heartbeat_interval is"), std::string::npos) << bad << ": " << e;
    EXPECT_NE(e.find("expected a value in [0, 3600] (0: the service keeps its own)"),
              std::string::npos)
        << bad << ": " << e;
  }
}

// The coupler forwards the DEM's state to the CFD in the frames it arrived in
// (DecodeContext::keepParticleFrames): the same bytes on the wire as a decoded and re-encoded
// state, without a copy of them.
namespace {
Message demReplyWith(const ParticleData& p) {
  Message m;
  m.header.step = 9;
  m.header.time = 12.5;
  m.header.sequence = 4;
  AdvanceReply r;
  r.stage = Stage::TwoWay;
  r.reachedTime = 12.5;
  r.particles = p;
  m.body = r;
  return m;
}
Message cfdRequestWith(std::optional<ParticleData> p, std::optional<ParticleFrames> f) {
  Message m;
  m.header.step = 10;
  m.header.time = 12.5;
  m.header.sequence = 7;
  m.body = Advance{Stage::TwoWay, 12.6,         1.5,          false,        std::move(p),
                   std::nullopt,  std::nullopt, std::nullopt, std::nullopt, std::move(f)};
  return m;
}
std::string bytesOf(const zmq::message_t& f) { return std::string(f.data<char>(), f.size()); }
// Every array of a ParticleData, exactly.
void expectSameParticles(const ParticleData& got, const ParticleData& want) {
  EXPECT_EQ(got.porosity, want.porosity);
  EXPECT_EQ(got.solidVelocity, want.solidVelocity);
  EXPECT_EQ(got.id, want.id);
  EXPECT_EQ(got.position, want.position);
  EXPECT_EQ(got.velocity, want.velocity);
  EXPECT_EQ(got.angularVelocity, want.angularVelocity);
  EXPECT_EQ(got.volume, want.volume);
  EXPECT_EQ(got.diameter, want.diameter);
  EXPECT_EQ(got.density, want.density);
}
}  // namespace

TEST(Codec, KeptParticleFramesAreForwardedAsTheSameBytesWithoutACopy) {
  const ParticleData p = particles(5);
  auto received = encode(demReplyWith(p));
  std::vector<const void*> at;
  for (const auto& f : received) at.push_back(f.data());
  DecodeContext keep;
  keep.grid = grid();
  keep.keepParticleFrames = true;
  Message m = decode(received, keep);
  auto& reply = std::get<AdvanceReply>(m.body);
  ASSERT_TRUE(reply.particleFrames);
  EXPECT_FALSE(reply.particles);
  EXPECT_EQ(reply.particleFrames->size(), 5u);
  EXPECT_EQ(reply.particleFrames->cellCount(), grid().cellCount());

  const auto forwarded = encode(cfdRequestWith(std::nullopt, reply.particleFrames));
  const auto reencoded = encode(cfdRequestWith(p, std::nullopt));
  ASSERT_EQ(forwarded.size(), reencoded.size());
  ASSERT_EQ(forwarded.size(), 10u);  // the envelope and the nine arrays
  for (std::size_t i = 0; i < forwarded.size(); ++i)
    EXPECT_EQ(bytesOf(forwarded[i]), bytesOf(reencoded[i])) << "frame " << i;
  // The arrays' frames share the received buffers.
  for (std::size_t i = 1; i < forwarded.size(); ++i)
    EXPECT_EQ(forwarded[i].data(), at[i]) << "frame " << i;

  // The CFD decodes them as ever; the arrays copied out, and made again, are the DEM's.
  auto toCfd = encode(cfdRequestWith(std::nullopt, reply.particleFrames));
  DecodeContext cfd;
  cfd.grid = grid();
  const auto a = std::get<Advance>(decode(toCfd, cfd).body);
  ASSERT_TRUE(a.particles);
  expectSameParticles(*a.particles, p);
  const ParticleData back = reply.particleFrames->toData();
  expectSameParticles(back, p);
  const auto again = encode(cfdRequestWith(std::nullopt, ParticleFrames::fromData(back)));
  for (std::size_t i = 0; i < again.size(); ++i)
    EXPECT_EQ(bytesOf(again[i]), bytesOf(reencoded[i])) << "frame " << i;

  try {
    encode(cfdRequestWith(p, reply.particleFrames));
    FAIL() << "an Advance with both particles and particle frames was encoded";
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), ExitCode::Internal);
    EXPECT_NE(std::string(e.what()).find("both particles and particle frames"), std::string::npos)
        << e.what();
  }
}

// A message the sender gives up (encode(Message&&), what Channel::send does) hands each array's
// buffer to its frame: the frames hold the very buffers the vectors had (no copy), carry the
// same bytes as the frames of the const encode, which copies (its frames are other buffers),
// and decode to the same values. Every kind of array: the DEM's particles, the CFD's forces,
// flow field and probes, output arrays, and a checkpoint's state.
TEST(Codec, AMessageGivenUpHandsItsArraysToTheFramesWithoutACopy) {
  const std::size_t cells = grid().cellCount();
  AdvanceReply r;
  r.stage = Stage::PreFlow;
  r.particles = particles(5);
  ForceData fd;
  for (std::uint64_t i = 0; i < 5; ++i) fd.id.push_back(100 + i);
  for (auto* v :
       {&fd.total, &fd.drag, &fd.pressureGradient, &fd.buoyancy, &fd.extension, &fd.torque})
    v->assign(5, Vec3(0.5, -1, 2));
  r.forces = fd;
  FlowFieldData flow;
  flow.velocity.assign(cells, Vec3(1, 0, 0));
  flow.pressure.assign(cells, 3.0);
  flow.pressureGradient.assign(cells, Vec3(0, 0, -9810));
  flow.porosity.assign(cells, 0.8);
  flow.k.assign(cells, 0.01);
  flow.epsilon.assign(cells, 0.002);
  r.flow = flow;
  r.probes = ProbeData{{Vec3(1, 2, 3)}, {4.0}, {0.5}};
  Message m;
  m.body = r;
  // The buffers in the order the arrays are written (particles, forces, flow, probes).
  std::vector<const void*> buffers;
  const auto at = [&](const auto&... v) {
    (buffers.push_back(static_cast<const void*>(v.data())), ...);
  };
  {
    const auto& b = std::get<AdvanceReply>(m.body);
    const ParticleData& p = *b.particles;
    at(p.porosity, p.solidVelocity, p.id, p.position, p.velocity, p.angularVelocity, p.volume,
       p.diameter, p.density);
    const ForceData& f = *b.forces;
    at(f.id, f.total, f.drag, f.pressureGradient, f.buoyancy, f.extension, f.torque);
    const FlowFieldData& w = *b.flow;
    at(w.velocity, w.pressure, w.pressureGradient, w.porosity, w.k, w.epsilon);
    at(b.probes->velocity, b.probes->pressure, b.probes->k);
  }
  const auto copied = encode(static_cast<const Message&>(m));
  auto given = encode(std::move(m));
  ASSERT_EQ(given.size(), 1 + buffers.size());
  ASSERT_EQ(copied.size(), given.size());
  for (std::size_t i = 0; i < given.size(); ++i) {
    EXPECT_EQ(bytesOf(given[i]), bytesOf(copied[i])) << "frame " << i;
    if (i == 0) continue;
    EXPECT_EQ(given[i].data(), buffers[i - 1]) << "frame " << i << " is not the array's buffer";
    EXPECT_NE(copied[i].data(), buffers[i - 1]) << "frame " << i;
  }
  DecodeContext ctx;
  ctx.grid = grid();
  const auto back = std::get<AdvanceReply>(decode(given, ctx).body);
  ASSERT_TRUE(back.particles && back.forces && back.flow && back.probes);
  expectSameParticles(*back.particles, particles(5));
  EXPECT_EQ(back.forces->torque, fd.torque);
  EXPECT_EQ(back.flow->epsilon, flow.epsilon);
  EXPECT_EQ(back.probes->k, std::vector<double>{0.5});

  Message out;
  OutputReply o;
  o.arrays.push_back({"velocity", "m/s", "particle", {2, 3}, {1, 2, 3, 4, 5, 6}, {}});
  o.arrays.push_back({"id", "1", "particle", {2}, {}, {5, 6}});
  const void* values = o.arrays[0].values.data();
  const void* ids = o.arrays[1].ids.data();
  out.body = std::move(o);
  auto outFrames = encode(std::move(out));
  ASSERT_EQ(outFrames.size(), 3u);
  EXPECT_EQ(outFrames[1].data(), values);
  EXPECT_EQ(outFrames[2].data(), ids);
  const auto outBack = std::get<OutputReply>(decode(outFrames, {}).body);
  EXPECT_EQ(outBack.arrays.at(0).values, (std::vector<double>{1, 2, 3, 4, 5, 6}));
  EXPECT_EQ(outBack.arrays.at(1).ids, (std::vector<std::uint64_t>{5, 6}));

  Message ck;
  ck.body = CheckpointReply{"t", "f", {1, 2, 3}};
  const void* state = std::get<CheckpointReply>(ck.body).state.data();
  auto ckFrames = encode(std::move(ck));
  ASSERT_EQ(ckFrames.size(), 2u);
  EXPECT_EQ(ckFrames[1].data(), state);
  EXPECT_EQ(std::get<CheckpointReply>(decode(ckFrames, {}).body).state,
            (std::vector<std::uint8_t>{1, 2, 3}));
}

TEST(Codec, KeptParticleFramesAreCheckedAsDecodedOnes) {
  struct Bad {
    const char* what;
    std::function<void(ParticleData&)> spoil;
    ExitCode code;
    std::vector<std::string> says;
  };
  const std::vector<Bad> bad = {
      {"NaN velocity",
       [](ParticleData& p) { p.velocity[2].y() = std::nan(""); },
       ExitCode::Numerical,
       {"particle_velocity", "particle id 102", "t = 12.5 s"}},
      {"infinite porosity",
       [](ParticleData& p) { p.porosity[grid().index(2, 1, 1)] = INFINITY; },
       ExitCode::Numerical,
       {"'porosity'", "cell (2, 1, 1)", "t = 12.5 s"}},
      {"porosity 1.5",
       [](ParticleData& p) { p.porosity[3] = 1.5; },
       ExitCode::Peer,
       {"porosity of cell 3 is 1.5", "expected a value in [0, 1]"}},
      {"negative volume",
       [](ParticleData& p) { p.volume[1] = -1; },
       ExitCode::Peer,
       {"particle id 101 has a non-positive volume"}},
      {"a short density array",
       [](ParticleData& p) { p.density.pop_back(); },
       ExitCode::Peer,
       {"particle_density", "expected 4"}},
  };
  for (const auto& b : bad) {
    ParticleData p = particles(4);
    b.spoil(p);
    std::string said[2];
    for (int k = 0; k < 2; ++k) {
      DecodeContext ctx;
      ctx.peer = "dem_service";
      ctx.grid = grid();
      ctx.keepParticleFrames = k == 1;
      auto frames = encode(demReplyWith(p));
      try {
        decode(frames, ctx);
        ADD_FAILURE() << b.what << (k ? " (frames kept)" : "") << " was accepted";
      } catch (const Error& e) {
        EXPECT_EQ(e.code(), b.code) << b.what << ": " << e.what();
        said[k] = e.what();
      }
    }
    EXPECT_EQ(said[1], said[0]) << b.what;
    for (const auto& s : b.says)
      EXPECT_NE(said[1].find(s), std::string::npos) << b.what << ": " << said[1];
  }
}

TEST(Codec, PackedRepeatedDoublesMatchRawValues) {
  std::vector<double> v(1000);
  for (std::size_t i = 0; i < v.size(); ++i) v[i] = std::sin(static_cast<double>(i));
  EXPECT_EQ(decodePackedDoubles(encodePackedDoubles(v)), v);
}

// Regressions found while writing the fuzz harnesses (bench/fuzz, docs/fuzzing.md).
namespace {
// An OutputReply whose one array is declared with `shape` and carried by `frameBytes` bytes.
std::vector<zmq::message_t> outputReplyWithShape(std::vector<std::uint64_t> shape,
                                                 std::size_t frameBytes,
                                                 armorflow::v1::DType dtype = armorflow::v1::DTYPE_FLOAT64) {
  armorflow::v1::Envelope env;
  env.mutable_header()->set_protocol_version(kProtocolVersion);
  env.mutable_header()->set_sequence(1);
  env.mutable_output_reply()->set_index(1);
  auto* a = env.add_arrays();
  a->set_name("out:velocity");
  a->set_dtype(dtype);
  for (auto s : shape) a->add_shape(s);
  a->set_frame(1);
  a->set_location("cell");
  std::string s;
  env.SerializeToString(&s);
  std::vector<zmq::message_t> frames;
  frames.emplace_back(s.data(), s.size());
  frames.emplace_back(std::string(frameBytes, '\0'));
  return frames;
}
}  // namespace

TEST(Codec, ShapeWhoseByteSizeWrapsAroundIsRefused) {
  // [1, 2^61 + 1] doubles: 8 * (2^61 + 1) bytes wraps to 8, so one double used to pass for an
  // array of 2^61 + 1 values, and the coupler then wrote that shape from an 8-byte buffer.
  auto frames = outputReplyWithShape({1, (1ULL << 61) + 1}, 8);
  EXPECT_NE(decodeError(frames).find("array 'out:velocity' has shape [1, 2305843009213693953], "
                                     "whose size in bytes does not fit in 64 bits"),
            std::string::npos)
      << decodeError(frames);
  // The same through the row count of a particle array: 2^61 ids in an empty frame.
  Message m;
  m.body = Advance{
      Stage::TwoWay, 1,           1, false, particles(2), std::nullopt, std::nullopt, std::nullopt,
      std::nullopt,  std::nullopt};
  auto adv = encode(m);
  armorflow::v1::Envelope env;
  ASSERT_TRUE(env.ParseFromArray(adv[0].data(), static_cast<int>(adv[0].size())));
  for (auto& a : *env.mutable_arrays())
    if (a.name() == "particle_id") {
      a.set_shape(0, 1ULL << 61);
      adv[a.frame()] = zmq::message_t(std::size_t{0});
    }
  std::string s;
  env.SerializeToString(&s);
  adv[0] = zmq::message_t(s.data(), s.size());
  EXPECT_NE(decodeError(adv).find("array 'particle_id' has shape [2305843009213693952], whose size "
                                  "in bytes does not fit in 64 bits"),
            std::string::npos)
      << decodeError(adv);
}

TEST(Codec, OutputArrayWithoutColumnsIsRefused) {
  auto frames = outputReplyWithShape({5, 0}, 0);
  EXPECT_NE(decodeError(frames).find("output array 'velocity' has shape [n, 0], expected at least "
                                     "one column"),
            std::string::npos)
      << decodeError(frames);
  // Two columns are fine.
  auto ok = outputReplyWithShape({5, 2}, 80);
  EXPECT_EQ(decodeError(ok), "");
}
