// libFuzzer harness: the message decoder, every Envelope body with its raw array frames
// (docs/fuzzing.md). The input is split into frames as FuzzInput.hpp describes. A decode must
// either return a message or throw armorflow::Error (peer or numerical); anything else (another
// exception, a sanitizer report, a trap) is a crash. A decoded message must survive a second
// round: encode() of it must decode again to the same kind of message.
#include <google/protobuf/stubs/logging.h>
#include <zmq.hpp>

#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <limits>
#include <memory>
#include <string>
#include <vector>

#include "FuzzInput.hpp"
#include "armorflow/common/Error.hpp"
#include "armorflow/wire/Codec.hpp"

using namespace armorflow;

namespace {
// Frames over caller-owned buffers, optionally at an odd address (no free: the buffers outlive
// the messages).
std::vector<zmq::message_t> toMessages(const std::vector<std::string>& parts, bool unaligned,
                                       std::vector<std::unique_ptr<char[]>>& storage) {
  std::vector<zmq::message_t> frames;
  frames.reserve(parts.size());
  for (const auto& p : parts) {
    if (!unaligned) {
      frames.emplace_back(p.data(), p.size());
      continue;
    }
    storage.push_back(std::make_unique<char[]>(p.size() + 1));
    char* at = storage.back().get() + 1;
    if (!p.empty()) std::memcpy(at, p.data(), p.size());
    frames.emplace_back(at, p.size(), nullptr, nullptr);
  }
  return frames;
}

// What the decoder promises about an accepted message: every array has the size its shape and
// its partners say (a consumer indexes by them without checking again).
void checkConsistent(const wire::Message& m, const wire::DecodeContext& ctx) {
  const std::size_t cells = ctx.grid ? ctx.grid->cellCount() : 0;
  auto particles = [&](const wire::ParticleData& p) {
    const std::size_t n = p.id.size();
    if (p.solidVelocity.size() != p.porosity.size() || p.position.size() != n ||
        p.velocity.size() != n || p.angularVelocity.size() != n || p.volume.size() != n ||
        p.diameter.size() != n || p.density.size() != n)
      std::abort();
    if (ctx.grid && p.porosity.size() != cells) std::abort();
  };
  auto forces = [&](const wire::ForceData& f) {
    const std::size_t n = f.id.size();
    if (f.total.size() != n || f.drag.size() != n || f.pressureGradient.size() != n ||
        f.buoyancy.size() != n || f.extension.size() != n || f.torque.size() != n)
      std::abort();
  };
  auto flow = [&](const wire::FlowFieldData& f) {
    const std::size_t n = f.velocity.size();
    if (f.pressure.size() != n || f.pressureGradient.size() != n || f.porosity.size() != n ||
        (!f.k.empty() && f.k.size() != n))
      std::abort();
    if (ctx.grid && n != cells) std::abort();
  };
  auto frames = [&](const wire::ParticleFrames& f) {
    const wire::ParticleData p = f.toData();
    if (p.size() != f.size() || p.porosity.size() != f.cellCount()) std::abort();
    particles(p);
  };
  if (const auto* a = std::get_if<wire::Advance>(&m.body)) {
    if (a->particles) particles(*a->particles);
    if (a->particleFrames) frames(*a->particleFrames);
    if (a->forces) forces(*a->forces);
    if (a->flow) flow(*a->flow);
  } else if (const auto* r = std::get_if<wire::AdvanceReply>(&m.body)) {
    if (r->particles) particles(*r->particles);
    if (r->particleFrames) frames(*r->particleFrames);
    if (r->forces) forces(*r->forces);
    if (r->flow) flow(*r->flow);
    if (r->probes && (r->probes->pressure.size() != r->probes->velocity.size() ||
                      (!r->probes->k.empty() && r->probes->k.size() != r->probes->velocity.size())))
      std::abort();
  } else if (const auto* o = std::get_if<wire::OutputReply>(&m.body)) {
    for (const auto& arr : o->arrays) {
      if (arr.shape.empty() || arr.shape.size() > 2) std::abort();
      std::size_t elements = 1;
      for (auto d : arr.shape) {
        if (d != 0 && elements > std::numeric_limits<std::size_t>::max() / d) std::abort();
        elements *= d;
      }
      if (elements != (arr.ids.empty() ? arr.values.size() : arr.ids.size())) std::abort();
    }
  } else if (const auto* s = std::get_if<wire::SetupReply>(&m.body)) {
    if (s->probePositions.size() != s->probeNames.size()) std::abort();
  }
}

bool expected(const Error& e) {
  return e.code() == ExitCode::Peer || e.code() == ExitCode::Numerical;
}
}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  // protobuf logs every string field with invalid UTF-8 to stderr before the parse fails (the
  // decoder then refuses the message): a line for most mutated inputs, which would bury a crash
  // report and slow the run.
  static const bool quiet = [] {
    google::protobuf::SetLogHandler(nullptr);
    return true;
  }();
  (void)quiet;
  if (size < 1) return 0;
  const std::uint8_t flags = data[0];
  wire::DecodeContext ctx;
  ctx.peer = "fuzzer";
  if (flags & fuzz::kKnowsGrid) ctx.grid = fuzz::seedGrid();
  ctx.checkFinite = !(flags & fuzz::kNoFiniteCheck);
  ctx.keepParticleFrames = flags & fuzz::kKeepParticleFrames;
  const auto parts = fuzz::splitFrames(data + 1, size - 1);
  std::vector<std::unique_ptr<char[]>> storage;
  auto frames = toMessages(parts, flags & fuzz::kUnaligned, storage);
  wire::Message m;
  try {
    m = wire::decode(frames, ctx);
  } catch (const Error& e) {
    if (!expected(e)) std::abort();
    return 0;
  }
  (void)wire::kindName(m.body);
  checkConsistent(m, ctx);
  auto again = wire::encode(m);
  try {
    const wire::Message m2 = wire::decode(again, ctx);
    if (m2.body.index() != m.body.index()) std::abort();
  } catch (const Error&) {
    std::abort();  // the decoder accepted a message whose re-encoding it refuses
  }
  return 0;
}
