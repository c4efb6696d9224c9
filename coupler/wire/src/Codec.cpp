#include "armorflow/wire/Codec.hpp"

#include <cmath>
#include <cstdint>
#include <cstring>
#include <functional>
#include <limits>
#include <memory>
#include <sstream>
#include <utility>

#include "armorflow/common/Error.hpp"
#include "armorflow/v1/coupling.pb.h"

namespace armorflow::wire {
namespace pb = armorflow::v1;

namespace detail {
struct FrameSet {
  std::vector<pb::ArrayRef> refs;  // as received; `frame` is set anew when encoded
  // One per ref. Mutable: zmq_msg_copy marks a frame as shared (the bytes are never written).
  mutable std::vector<zmq::message_t> frames;
  std::size_t particles = 0, cells = 0;
};
}  // namespace detail

const char* roleName(Role r) {
  switch (r) {
    case Role::Coupler: return "coupler";
    case Role::Dem: return "dem";
    case Role::Cfd: return "cfd";
    default: return "unspecified";
  }
}
const char* stageName(Stage s) {
  switch (s) {
    case Stage::PreFlow: return "pre-flow";
    case Stage::OneWay: return "one-way";
    case Stage::TwoWay: return "two-way";
    case Stage::Settle: return "settle";
    default: return "unspecified";
  }
}
const char* kindName(const Body& body) {
  static const char* names[] = {"Hello",         "HelloReply",    "RunSetup",
                                "SetupReply",    "TimeStep",      "Ack",
                                "Advance",       "AdvanceReply",  "OutputRequest",
                                "OutputReply",   "CheckpointRequest", "CheckpointReply",
                                "RestartRequest", "Heartbeat",    "Shutdown",
                                "Error"};
  return names[body.index()];
}

namespace {

static_assert(sizeof(Vec3) == 3 * sizeof(double), "Vec3 must be three packed doubles");

// ---------------------------------------------------------------- writing
class Writer {
 public:
  explicit Writer(pb::Envelope& env) : env_(env) { frames_.emplace_back(); }
  void doubles(const std::string& name, const double* data, std::size_t n, std::size_t cols,
               const std::string& unit, const std::string& location = "") {
    add(name, pb::DTYPE_FLOAT64, data, n * cols * sizeof(double), n, cols, unit, location);
  }
  void vec3(const std::string& name, const std::vector<Vec3>& v, const std::string& unit,
            const std::string& location = "") {
    doubles(name, v.empty() ? nullptr : v[0].data(), v.size(), 3, unit, location);
  }
  void scalars(const std::string& name, const std::vector<double>& v, const std::string& unit,
               const std::string& location = "") {
    doubles(name, v.data(), v.size(), 1, unit, location);
  }
  void ids(const std::string& name, const std::vector<std::uint64_t>& v,
           const std::string& location = "") {
    add(name, pb::DTYPE_UINT64, v.data(), v.size() * sizeof(std::uint64_t), v.size(), 1, "1",
        location);
  }
  void bytes(const std::string& name, const std::vector<std::uint8_t>& v) {
    add(name, pb::DTYPE_UINT8, v.data(), v.size(), v.size(), 1, "1", "");
  }
  // The same from vectors the caller gives up: the frame takes over the vector's buffer (no
  // copy of the bytes; ZeroMQ frees it once sent).
  void doubles(const std::string& name, std::vector<double>&& v, std::size_t n, std::size_t cols,
               const std::string& unit, const std::string& location = "") {
    adopt(name, pb::DTYPE_FLOAT64, std::move(v), n, cols, unit, location);
  }
  void vec3(const std::string& name, std::vector<Vec3>&& v, const std::string& unit,
            const std::string& location = "") {
    const std::size_t n = v.size();
    adopt(name, pb::DTYPE_FLOAT64, std::move(v), n, 3, unit, location);
  }
  void scalars(const std::string& name, std::vector<double>&& v, const std::string& unit,
               const std::string& location = "") {
    const std::size_t n = v.size();
    adopt(name, pb::DTYPE_FLOAT64, std::move(v), n, 1, unit, location);
  }
  void ids(const std::string& name, std::vector<std::uint64_t>&& v,
           const std::string& location = "") {
    const std::size_t n = v.size();
    adopt(name, pb::DTYPE_UINT64, std::move(v), n, 1, "1", location);
  }
  void bytes(const std::string& name, std::vector<std::uint8_t>&& v) {
    const std::size_t n = v.size();
    adopt(name, pb::DTYPE_UINT8, std::move(v), n, 1, "1", "");
  }
  // An array as it arrived: its description and its frame, shared (no copy of the bytes).
  void forward(const pb::ArrayRef& ref, zmq::message_t& frame) {
    pb::ArrayRef* a = env_.add_arrays();
    *a = ref;
    a->set_frame(static_cast<std::uint32_t>(frames_.size()));
    frames_.emplace_back();
    frames_.back().copy(frame);
  }
  std::vector<zmq::message_t> finish() {
    std::string s;
    env_.SerializeToString(&s);
    frames_[0] = zmq::message_t(s.data(), s.size());
    return std::move(frames_);
  }

 private:
  void add(const std::string& name, pb::DType t, const void* data, std::size_t bytes,
           std::size_t n, std::size_t cols, const std::string& unit, const std::string& loc) {
    pb::ArrayRef* a = env_.add_arrays();
    a->set_name(name);
    a->set_dtype(t);
    a->add_shape(n);
    if (cols != 1) a->add_shape(cols);
    a->set_frame(static_cast<std::uint32_t>(frames_.size()));
    a->set_unit(unit);
    a->set_location(loc);
    frames_.emplace_back(bytes);
    if (bytes) std::memcpy(frames_.back().data(), data, bytes);
  }
  template <class T>
  void adopt(const std::string& name, pb::DType t, std::vector<T>&& v, std::size_t n,
             std::size_t cols, const std::string& unit, const std::string& loc) {
    // The array described as add() does (an empty frame), then, unless empty, a frame over the
    // vector's own buffer: the vector lives on the heap until ZeroMQ releases the frame
    // (possibly on its I/O thread).
    add(name, t, nullptr, 0, n, cols, unit, loc);
    const std::size_t bytes = v.size() * sizeof(T);
    if (bytes == 0) return;
    auto keep = std::make_unique<std::vector<T>>(std::move(v));
    frames_.back() = zmq::message_t(
        keep->data(), bytes, [](void*, void* hint) { delete static_cast<std::vector<T>*>(hint); },
        keep.get());
    keep.release();  // now the frame's
  }
  pb::Envelope& env_;
  std::vector<zmq::message_t> frames_;
};

void putGrid(const GridSpec& g, pb::Grid* out) {
  for (int d = 0; d < 3; ++d) {
    out->add_origin(g.origin[d]);
    out->add_spacing(g.spacing[d]);
    out->add_counts(g.counts[static_cast<std::size_t>(d)]);
  }
}

// The arrays of a ParticleData, in the order writeParticles writes them.
constexpr const char* kParticleArrays[] = {
    "porosity",          "solid_velocity",    "particle_id",
    "particle_position", "particle_velocity", "particle_angular_velocity",
    "particle_volume",   "particle_diameter", "particle_density"};

// The write functions take the data as const (copied into the frames) or as an rvalue (each
// array's buffer handed to its frame): P is `const X&` or `X`.
#define AF_FWD(member) std::forward<P>(p).member
template <class P>
void writeParticles(Writer& w, P&& p) {
  w.scalars("porosity", AF_FWD(porosity), "1", "cell");
  w.vec3("solid_velocity", AF_FWD(solidVelocity), "m/s", "cell");
  w.ids("particle_id", AF_FWD(id), "particle");
  w.vec3("particle_position", AF_FWD(position), "m", "particle");
  w.vec3("particle_velocity", AF_FWD(velocity), "m/s", "particle");
  w.vec3("particle_angular_velocity", AF_FWD(angularVelocity), "rad/s", "particle");
  w.scalars("particle_volume", AF_FWD(volume), "m^3", "particle");
  w.scalars("particle_diameter", AF_FWD(diameter), "m", "particle");
  w.scalars("particle_density", AF_FWD(density), "kg/m^3", "particle");
}
void forwardParticles(Writer& w, const ParticleFrames& p) {
  const detail::FrameSet& fs = p.frameSet();
  for (std::size_t i = 0; i < fs.refs.size(); ++i) w.forward(fs.refs[i], fs.frames[i]);
}
template <class P>
void writeForces(Writer& w, P&& p) {
  w.ids("force_id", AF_FWD(id), "particle");
  w.vec3("force_total", AF_FWD(total), "N", "particle");
  w.vec3("force_drag", AF_FWD(drag), "N", "particle");
  w.vec3("force_pressure_gradient", AF_FWD(pressureGradient), "N", "particle");
  w.vec3("force_buoyancy", AF_FWD(buoyancy), "N", "particle");
  w.vec3("force_extension", AF_FWD(extension), "N", "particle");
  w.vec3("force_torque", AF_FWD(torque), "N m", "particle");
}
template <class P>
void writeFlow(Writer& w, P&& p) {
  w.vec3("flow_velocity", AF_FWD(velocity), "m/s", "cell");
  w.scalars("flow_pressure", AF_FWD(pressure), "Pa", "cell");
  w.vec3("flow_pressure_gradient", AF_FWD(pressureGradient), "Pa/m", "cell");
  w.scalars("flow_porosity", AF_FWD(porosity), "1", "cell");
  if (!p.k.empty()) w.scalars("flow_k", AF_FWD(k), "m^2/s^2", "cell");
  if (!p.epsilon.empty()) w.scalars("flow_epsilon", AF_FWD(epsilon), "m^2/s^3", "cell");
}
template <class P>
void writeProbes(Writer& w, P&& p) {
  w.vec3("probe_velocity", AF_FWD(velocity), "m/s", "probe");
  w.scalars("probe_pressure", AF_FWD(pressure), "Pa", "probe");
  if (!p.k.empty()) w.scalars("probe_k", AF_FWD(k), "m^2/s^2", "probe");
}
#undef AF_FWD

pb::Role toPb(Role r) { return static_cast<pb::Role>(static_cast<int>(r)); }
pb::Stage toPb(Stage s) { return static_cast<pb::Stage>(static_cast<int>(s)); }

// ---------------------------------------------------------------- reading
class Reader {
 public:
  Reader(const pb::Envelope& env, std::vector<zmq::message_t>& frames, const DecodeContext& ctx,
         double time)
      : env_(env), frames_(frames), ctx_(ctx), time_(time) {
    used_.assign(frames.size(), 0);
    used_[0] = 1;
    for (int i = 0; i < env.arrays_size(); ++i) {
      const auto& a = env.arrays(i);
      if (a.frame() == 0 || a.frame() >= frames.size())
        fail("array '" + a.name() + "' refers to frame " + std::to_string(a.frame()) +
             " but the message has frames 1.." + std::to_string(frames.size() - 1));
      if (used_[a.frame()]) fail("frame " + std::to_string(a.frame()) + " is used twice");
      used_[a.frame()] = 1;
    }
    for (std::size_t f = 1; f < frames.size(); ++f)
      if (!used_[f]) fail("frame " + std::to_string(f) + " is not described by any array");
  }

  [[noreturn]] void fail(const std::string& why) const {
    throw peerError("malformed message from " + ctx_.peer + " (" + kindName_ + "): " + why);
  }
  void setKind(const std::string& k) { kindName_ = k; }

  const pb::ArrayRef* find(const std::string& name) const {
    for (const auto& a : env_.arrays())
      if (a.name() == name) return &a;
    return nullptr;
  }
  bool has(const std::string& name) const { return find(name) != nullptr; }

  // Reads a float64 array with `cols` columns; `rows` is checked when not npos. One pass over
  // the frame: the finite check reads the frame, the copy constructs the vector directly.
  std::vector<double> doubles(const std::string& name, std::size_t cols, std::size_t rows,
                              bool cellArray = false) const {
    const double* p = checkedDoubles(name, cols, rows, cellArray);
    const std::size_t n = frames_[find(name)->frame()].size() / sizeof(double);
    return std::vector<double>(p, p + n);
  }
  std::vector<Vec3> vec3(const std::string& name, std::size_t rows, bool cell = false) const {
    const double* p = checkedDoubles(name, 3, rows, cell);
    const std::size_t n = frames_[find(name)->frame()].size() / (3 * sizeof(double));
    std::vector<Vec3> v;
    v.reserve(n);
    for (std::size_t i = 0; i < n; ++i) v.emplace_back(p[3 * i], p[3 * i + 1], p[3 * i + 2]);
    return v;
  }
  // Validates the array and returns a pointer to its values in the frame (aligned: ZeroMQ
  // message buffers are malloc'ed; checked below).
  const double* checkedDoubles(const std::string& name, std::size_t cols, std::size_t rows,
                               bool cellArray) const {
    const pb::ArrayRef* a = need(name, pb::DTYPE_FLOAT64, cols, rows);
    const auto& fr = frames_[a->frame()];
    const double* p = static_cast<const double*>(fr.data());
    if (reinterpret_cast<std::uintptr_t>(p) % alignof(double) != 0) {
      aligned_.emplace_back(fr.size() / sizeof(double));
      std::memcpy(aligned_.back().data(), fr.data(), fr.size());
      p = aligned_.back().data();
    }
    if (ctx_.checkFinite) {
      const std::size_t n = fr.size() / sizeof(double);
      for (std::size_t i = 0; i < n; ++i) {
        if (!std::isfinite(p[i])) nonFinite(name, i / cols, p[i], cellArray);
      }
    }
    return p;
  }
  std::vector<std::uint64_t> ids(const std::string& name, std::size_t rows) const {
    const pb::ArrayRef* a = need(name, pb::DTYPE_UINT64, 1, rows);
    const auto& fr = frames_[a->frame()];
    std::vector<std::uint64_t> out(fr.size() / sizeof(std::uint64_t));
    if (!out.empty()) std::memcpy(out.data(), fr.data(), fr.size());
    return out;
  }
  std::vector<std::uint8_t> bytes(const std::string& name) const {
    const pb::ArrayRef* a = need(name, pb::DTYPE_UINT8, 1, std::string::npos);
    const auto& fr = frames_[a->frame()];
    const auto* p = static_cast<const std::uint8_t*>(fr.data());
    return std::vector<std::uint8_t>(p, p + fr.size());
  }
  std::size_t rowsOf(const std::string& name) const {
    const pb::ArrayRef* a = find(name);
    if (!a) fail("required array '" + name + "' is missing");
    if (a->shape_size() < 1) fail("array '" + name + "' has no shape");
    return a->shape(0);
  }
  std::size_t cells() const { return ctx_.grid ? ctx_.grid->cellCount() : std::string::npos; }
  // Moves an array's frame out of the message, with its description (after its checks).
  std::pair<pb::ArrayRef, zmq::message_t> take(const std::string& name) {
    const pb::ArrayRef* a = find(name);
    if (!a) fail("required array '" + name + "' is missing");
    return {*a, std::move(frames_[a->frame()])};
  }

 private:
  const pb::ArrayRef* need(const std::string& name, pb::DType t, std::size_t cols,
                           std::size_t rows) const {
    const pb::ArrayRef* a = find(name);
    if (!a) fail("required array '" + name + "' is missing");
    if (a->dtype() != t)
      fail("array '" + name + "' has dtype " + pb::DType_Name(a->dtype()) + ", expected " +
           pb::DType_Name(t));
    const std::size_t wantDims = cols == 1 ? 1 : 2;
    if (static_cast<std::size_t>(a->shape_size()) != wantDims ||
        (wantDims == 2 && a->shape(1) != cols))
      fail("array '" + name + "' has shape " + shapeText(*a) + ", expected [n" +
           (cols == 1 ? "" : ", " + std::to_string(cols)) + "]");
    if (rows != std::string::npos && a->shape(0) != rows)
      fail("array '" + name + "' has " + std::to_string(a->shape(0)) + " rows, expected " +
           std::to_string(rows));
    const std::size_t elem = t == pb::DTYPE_FLOAT64 || t == pb::DTYPE_UINT64 ? 8 : 1;
    // The shape's byte size, refused when it does not fit in 64 bits: a wrapped product would
    // let a tiny frame pass for a huge shape (and the shape travels on into the output).
    const std::size_t maxBytes = std::numeric_limits<std::size_t>::max();
    if (cols > maxBytes / elem || (cols > 0 && a->shape(0) > maxBytes / (cols * elem)))
      fail("array '" + name + "' has shape " + shapeText(*a) +
           ", whose size in bytes does not fit in 64 bits");
    const std::size_t want = a->shape(0) * cols * elem;
    if (frames_[a->frame()].size() != want)
      fail("array '" + name + "' frame has " + std::to_string(frames_[a->frame()].size()) +
           " bytes, its shape " + shapeText(*a) + " needs " + std::to_string(want));
    return a;
  }
  static std::string shapeText(const pb::ArrayRef& a) {
    std::string s = "[";
    for (int i = 0; i < a.shape_size(); ++i) s += (i ? ", " : "") + std::to_string(a.shape(i));
    return s + "]";
  }
  [[noreturn]] void nonFinite(const std::string& name, std::size_t row, double v,
                              bool cellArray) const {
    std::ostringstream o;
    o << "non-finite value " << v << " in '" << name << "' from " << ctx_.peer << " at ";
    if (cellArray && ctx_.grid) {
      const auto& c = ctx_.grid->counts;
      const std::size_t nx = static_cast<std::size_t>(c[0]), ny = static_cast<std::size_t>(c[1]);
      o << "cell (" << row % nx << ", " << (row / nx) % ny << ", " << row / (nx * ny) << ")";
    } else if (cellArray) {
      o << "cell " << row;
    } else if (particleIds_ && row < particleIds_->size()) {
      o << "particle id " << (*particleIds_)[row];
    } else {
      o << "row " << row;
    }
    o << ", simulated time t = " << time_ << " s";
    throw numericalError(o.str());
  }

 public:
  const std::vector<std::uint64_t>* particleIds_ = nullptr;

 private:
  const pb::Envelope& env_;
  std::vector<zmq::message_t>& frames_;
  const DecodeContext& ctx_;
  double time_;
  std::vector<char> used_;  // (not vector<bool>: GCC 12 -Wnull-dereference false positive)
  std::string kindName_ = "?";
  mutable std::vector<std::vector<double>> aligned_;  // copies of unaligned frames (rare)
};

// A ParticleData's arrays checked on their frames: shapes against the grid and each other,
// NaN/Inf (naming the cell or particle), positive volume, diameter and density, porosity in
// [0, 1]. Pointers into the frames (or aligned copies), valid while the Reader is.
struct ParticleArrays {
  std::size_t cells = 0;
  std::vector<std::uint64_t> id;
  const double *porosity, *solidVelocity, *position, *velocity, *angularVelocity, *volume,
      *diameter, *density;
};
ParticleArrays checkParticles(Reader& r) {
  ParticleArrays a{};
  a.porosity = r.checkedDoubles("porosity", 1, r.cells(), true);
  a.cells = r.rowsOf("porosity");
  a.solidVelocity = r.checkedDoubles("solid_velocity", 3, a.cells, true);
  a.id = r.ids("particle_id", std::string::npos);
  r.particleIds_ = &a.id;
  const std::size_t n = a.id.size();
  a.position = r.checkedDoubles("particle_position", 3, n, false);
  a.velocity = r.checkedDoubles("particle_velocity", 3, n, false);
  a.angularVelocity = r.checkedDoubles("particle_angular_velocity", 3, n, false);
  a.volume = r.checkedDoubles("particle_volume", 1, n, false);
  a.diameter = r.checkedDoubles("particle_diameter", 1, n, false);
  a.density = r.checkedDoubles("particle_density", 1, n, false);
  r.particleIds_ = nullptr;
  for (std::size_t i = 0; i < n; ++i) {
    if (!(a.volume[i] > 0) || !(a.diameter[i] > 0) || !(a.density[i] > 0))
      r.fail("particle id " + std::to_string(a.id[i]) +
             " has a non-positive volume, diameter or density");
  }
  for (std::size_t c = 0; c < a.cells; ++c) {
    if (a.porosity[c] < 0.0 || a.porosity[c] > 1.0 + 1e-12)
      r.fail("porosity of cell " + std::to_string(c) + " is " + std::to_string(a.porosity[c]) +
             ", expected a value in [0, 1]");
  }
  return a;
}
std::vector<Vec3> toVec3(const double* p, std::size_t n) {
  std::vector<Vec3> v;
  v.reserve(n);
  for (std::size_t i = 0; i < n; ++i) v.emplace_back(p[3 * i], p[3 * i + 1], p[3 * i + 2]);
  return v;
}
ParticleData readParticles(Reader& r) {
  ParticleArrays a = checkParticles(r);
  const std::size_t n = a.id.size();
  ParticleData p;
  p.porosity.assign(a.porosity, a.porosity + a.cells);
  p.solidVelocity = toVec3(a.solidVelocity, a.cells);
  p.id = std::move(a.id);
  p.position = toVec3(a.position, n);
  p.velocity = toVec3(a.velocity, n);
  p.angularVelocity = toVec3(a.angularVelocity, n);
  p.volume.assign(a.volume, a.volume + n);
  p.diameter.assign(a.diameter, a.diameter + n);
  p.density.assign(a.density, a.density + n);
  return p;
}
// The same checks, and the frames kept as they are (DecodeContext::keepParticleFrames).
ParticleFrames keepParticles(Reader& r) {
  const ParticleArrays a = checkParticles(r);
  auto fs = std::make_shared<detail::FrameSet>();
  fs->particles = a.id.size();
  fs->cells = a.cells;
  for (const char* name : kParticleArrays) {
    auto [ref, frame] = r.take(name);
    fs->refs.push_back(std::move(ref));
    fs->frames.push_back(std::move(frame));
  }
  return ParticleFrames(std::move(fs));
}
ForceData readForces(Reader& r) {
  ForceData f;
  f.id = r.ids("force_id", std::string::npos);
  r.particleIds_ = &f.id;
  const std::size_t n = f.id.size();
  f.total = r.vec3("force_total", n);
  f.drag = r.vec3("force_drag", n);
  f.pressureGradient = r.vec3("force_pressure_gradient", n);
  f.buoyancy = r.vec3("force_buoyancy", n);
  f.extension = r.vec3("force_extension", n);
  f.torque = r.vec3("force_torque", n);
  r.particleIds_ = nullptr;
  return f;
}
FlowFieldData readFlow(Reader& r) {
  FlowFieldData f;
  f.velocity = r.vec3("flow_velocity", r.cells(), true);
  const std::size_t n = f.velocity.size();
  f.pressure = r.doubles("flow_pressure", 1, n, true);
  f.pressureGradient = r.vec3("flow_pressure_gradient", n, true);
  f.porosity = r.doubles("flow_porosity", 1, n, true);
  if (r.has("flow_k")) f.k = r.doubles("flow_k", 1, n, true);
  if (r.has("flow_epsilon")) f.epsilon = r.doubles("flow_epsilon", 1, n, true);
  return f;
}
ProbeData readProbes(Reader& r) {
  ProbeData p;
  p.velocity = r.vec3("probe_velocity", std::string::npos);
  p.pressure = r.doubles("probe_pressure", 1, p.velocity.size());
  if (r.has("probe_k")) p.k = r.doubles("probe_k", 1, p.velocity.size());
  return p;
}

GridSpec readGrid(const pb::Grid& g, const Reader& r) {
  if (g.origin_size() != 3 || g.spacing_size() != 3 || g.counts_size() != 3)
    r.fail("grid needs 3 values each for origin, spacing and counts");
  GridSpec s;
  for (int d = 0; d < 3; ++d) {
    s.origin[d] = g.origin(d);
    s.spacing[d] = g.spacing(d);
    s.counts[static_cast<std::size_t>(d)] = g.counts(d);
    if (!(g.spacing(d) > 0) || !std::isfinite(g.spacing(d)) || !std::isfinite(g.origin(d)))
      r.fail("grid spacing must be positive and finite");
    if (g.counts(d) < 1 || g.counts(d) > 100000) r.fail("grid counts must be in [1, 100000]");
  }
  if (s.cellCount() > 200'000'000ULL) r.fail("grid has more than 2e8 cells");
  return s;
}

}  // namespace

// ---------------------------------------------------------------- encode
namespace {
// M is `const Message&` (arrays copied into the frames) or `Message` (arrays handed over).
template <class M>
std::vector<zmq::message_t> encodeMessage(M&& m) {
  pb::Envelope env;
  auto* h = env.mutable_header();
  h->set_protocol_version(m.header.protocolVersion);
  h->set_step(m.header.step);
  h->set_time(m.header.time);
  h->set_sender(toPb(m.header.sender));
  h->set_sequence(m.header.sequence);
  Writer w(env);
  std::visit(
      [&](auto&& b) {
        using T = std::decay_t<decltype(b)>;
        using B = decltype(b);
        if constexpr (std::is_same_v<T, Hello>) {
          auto* x = env.mutable_hello();
          x->set_coupler_name(b.couplerName);
          x->set_coupler_version(b.couplerVersion);
          x->set_expected_role(toPb(b.expectedRole));
        } else if constexpr (std::is_same_v<T, HelloReply>) {
          auto* x = env.mutable_hello_reply();
          x->set_solver_name(b.solverName);
          x->set_solver_version(b.solverVersion);
          x->set_role(toPb(b.role));
          for (const auto& c : b.capabilities) x->add_capabilities(c);
        } else if constexpr (std::is_same_v<T, RunSetup>) {
          auto* x = env.mutable_setup();
          putGrid(b.grid, x->mutable_grid());
          x->set_start_time(b.startTime);
          x->set_end_time(b.endTime);
          x->set_coupling_interval(b.couplingInterval);
          x->set_max_inlet_velocity(b.maxInletVelocity);
          x->set_solver_config_yaml(b.solverConfigYaml);
          x->set_force_config_yaml(b.forceConfigYaml);
          for (int d = 0; d < 3; ++d) x->add_gravity(b.gravity[d]);
          x->set_fluid_density(b.fluidDensity);
          x->set_fluid_viscosity(b.fluidViscosity);
          x->set_run_id(b.runId);
          x->set_heartbeat_interval(b.heartbeatInterval);
        } else if constexpr (std::is_same_v<T, SetupReply>) {
          auto* x = env.mutable_setup_reply();
          x->set_stable_time_step(b.stableTimeStep);
          x->set_particle_count(b.particleCount);
          x->set_cell_count(b.cellCount);
          x->set_min_particle_diameter(b.minParticleDiameter);
          x->set_min_particle_density(b.minParticleDensity);
          for (const auto& n : b.probeNames) x->add_probe_names(n);
          for (const auto& p : b.probePositions)
            for (int d = 0; d < 3; ++d) x->add_probe_positions(p[d]);
        } else if constexpr (std::is_same_v<T, TimeStep>) {
          auto* x = env.mutable_time_step();
          x->set_dem_time_step(b.demTimeStep);
          x->set_cfd_time_step(b.cfdTimeStep);
          x->set_coupling_interval(b.couplingInterval);
          x->set_dem_substeps(b.demSubsteps);
        } else if constexpr (std::is_same_v<T, Ack>) {
          env.mutable_ack();
        } else if constexpr (std::is_same_v<T, Advance>) {
          auto* x = env.mutable_advance();
          x->set_stage(toPb(b.stage));
          x->set_target_time(b.targetTime);
          x->set_inlet_velocity(b.inletVelocity);
          x->set_new_stage(b.newStage);
          if (b.loadFactor) x->set_load_factor(*b.loadFactor);
          if (b.wantState) x->set_want_state(*b.wantState);
          if (b.particles && b.particleFrames)
            throw Error(ExitCode::Internal,
                        "an Advance carries both particles and particle frames");
          if (b.particles) writeParticles(w, *std::forward<B>(b).particles);
          if (b.particleFrames) forwardParticles(w, *b.particleFrames);
          if (b.forces) writeForces(w, *std::forward<B>(b).forces);
          if (b.flow) writeFlow(w, *std::forward<B>(b).flow);
        } else if constexpr (std::is_same_v<T, AdvanceReply>) {
          auto* x = env.mutable_advance_reply();
          x->set_stage(toPb(b.stage));
          x->set_reached_time(b.reachedTime);
          x->set_iterations(b.iterations);
          x->set_residual(b.residual);
          x->set_max_velocity(b.maxVelocity);
          x->set_warnings(b.warnings);
          x->set_stable_time_step(b.stableTimeStep);
          x->set_kinetic_energy(b.kineticEnergy);
          x->set_compute_seconds(b.computeSeconds);
          if (b.momentumResidual) x->set_momentum_residual(*b.momentumResidual);
          if (b.particles && b.particleFrames)
            throw Error(ExitCode::Internal,
                        "an AdvanceReply carries both particles and particle frames");
          if (b.particles) writeParticles(w, *std::forward<B>(b).particles);
          if (b.particleFrames) forwardParticles(w, *b.particleFrames);
          if (b.forces) writeForces(w, *std::forward<B>(b).forces);
          if (b.flow) writeFlow(w, *std::forward<B>(b).flow);
          if (b.probes) writeProbes(w, *std::forward<B>(b).probes);
        } else if constexpr (std::is_same_v<T, OutputRequest>) {
          env.mutable_output_request()->set_index(b.index);
        } else if constexpr (std::is_same_v<T, OutputReply>) {
          env.mutable_output_reply()->set_index(b.index);
          for (auto&& a : std::forward<B>(b).arrays) {
            const std::size_t rows = a.shape.empty() ? 0 : a.shape[0];
            const std::size_t cols = a.shape.size() > 1 ? a.shape[1] : 1;
            using A = decltype(a);
            if constexpr (std::is_const_v<std::remove_reference_t<A>>) {
              if (!a.ids.empty() || (a.values.empty() && rows > 0))
                w.ids("out:" + a.name, a.ids, a.location);
              else
                w.doubles("out:" + a.name, a.values.data(), rows, cols, a.unit, a.location);
            } else {
              if (!a.ids.empty() || (a.values.empty() && rows > 0))
                w.ids("out:" + a.name, std::move(a.ids), a.location);
              else
                w.doubles("out:" + a.name, std::move(a.values), rows, cols, a.unit, a.location);
            }
          }
        } else if constexpr (std::is_same_v<T, CheckpointRequest>) {
          env.mutable_checkpoint_request()->set_tag(b.tag);
        } else if constexpr (std::is_same_v<T, CheckpointReply>) {
          auto* x = env.mutable_checkpoint_reply();
          x->set_tag(b.tag);
          x->set_format(b.format);
          w.bytes("state", std::forward<B>(b).state);
        } else if constexpr (std::is_same_v<T, RestartRequest>) {
          env.mutable_restart_request()->set_tag(b.tag);
          w.bytes("state", std::forward<B>(b).state);
        } else if constexpr (std::is_same_v<T, Heartbeat>) {
          env.mutable_heartbeat()->set_busy_seconds(b.busySeconds);
        } else if constexpr (std::is_same_v<T, Shutdown>) {
          env.mutable_shutdown()->set_reason(b.reason);
        } else if constexpr (std::is_same_v<T, ErrorMsg>) {
          auto* x = env.mutable_error();
          x->set_code(b.code);
          x->set_text(b.text);
          x->set_origin(b.origin);
        }
      },
      std::forward<M>(m).body);
  return w.finish();
}
}  // namespace

std::vector<zmq::message_t> encode(const Message& m) { return encodeMessage(m); }
std::vector<zmq::message_t> encode(Message&& m) { return encodeMessage(std::move(m)); }

// ---------------------------------------------------------------- decode
Message decode(std::vector<zmq::message_t>& frames, const DecodeContext& ctx) {
  if (frames.empty()) throw peerError("malformed message from " + ctx.peer + ": no frames");
  if (frames.size() > ctx.maxFrames)
    throw peerError("malformed message from " + ctx.peer + ": " + std::to_string(frames.size()) +
                    " frames, at most " + std::to_string(ctx.maxFrames) + " expected");
  pb::Envelope env;
  if (!env.ParseFromArray(frames[0].data(), static_cast<int>(frames[0].size())))
    throw peerError("malformed message from " + ctx.peer + ": frame 0 (" +
                    std::to_string(frames[0].size()) + " bytes) is not a protocol Envelope");
  if (!env.has_header())
    throw peerError("malformed message from " + ctx.peer + ": the envelope has no header");
  const auto& h = env.header();
  if (h.protocol_version() != kProtocolVersion)
    throw peerError("protocol version mismatch: " + ctx.peer + " speaks version " +
                    std::to_string(h.protocol_version()) + ", this program speaks version " +
                    std::to_string(kProtocolVersion));
  if (env.body_case() == pb::Envelope::BODY_NOT_SET)
    throw peerError("malformed message from " + ctx.peer + ": the envelope carries no message");
  Message m;
  m.header.protocolVersion = h.protocol_version();
  m.header.step = h.step();
  m.header.time = h.time();
  m.header.sender = static_cast<Role>(h.sender());
  m.header.sequence = h.sequence();
  if (!std::isfinite(m.header.time))
    throw peerError("malformed message from " + ctx.peer + ": header time is not finite");
  Reader r(env, frames, ctx, m.header.time);
  switch (env.body_case()) {
    case pb::Envelope::kHello: {
      r.setKind("Hello");
      const auto& x = env.hello();
      m.body = Hello{x.coupler_name(), x.coupler_version(), static_cast<Role>(x.expected_role())};
      break;
    }
    case pb::Envelope::kHelloReply: {
      r.setKind("HelloReply");
      const auto& x = env.hello_reply();
      HelloReply b{x.solver_name(), x.solver_version(), static_cast<Role>(x.role()), {}};
      for (const auto& c : x.capabilities()) b.capabilities.push_back(c);
      m.body = b;
      break;
    }
    case pb::Envelope::kSetup: {
      r.setKind("RunSetup");
      const auto& x = env.setup();
      RunSetup b;
      b.grid = readGrid(x.grid(), r);
      b.startTime = x.start_time();
      b.endTime = x.end_time();
      b.couplingInterval = x.coupling_interval();
      b.maxInletVelocity = x.max_inlet_velocity();
      b.solverConfigYaml = x.solver_config_yaml();
      b.forceConfigYaml = x.force_config_yaml();
      if (x.gravity_size() != 3) r.fail("gravity needs 3 values");
      b.gravity = Vec3(x.gravity(0), x.gravity(1), x.gravity(2));
      b.fluidDensity = x.fluid_density();
      b.fluidViscosity = x.fluid_viscosity();
      b.runId = x.run_id();
      b.heartbeatInterval = x.heartbeat_interval();
      if (!(b.heartbeatInterval >= 0.0 && b.heartbeatInterval <= 3600.0))
        r.fail("RunSetup heartbeat_interval is " + std::to_string(b.heartbeatInterval) +
               " s, expected a value in [0, 3600] (0: the service keeps its own)");
      if (!(b.fluidDensity > 0) || !(b.fluidViscosity > 0))
        r.fail("fluid density and viscosity must be positive");
      m.body = b;
      break;
    }
    case pb::Envelope::kSetupReply: {
      r.setKind("SetupReply");
      const auto& x = env.setup_reply();
      SetupReply b;
      b.stableTimeStep = x.stable_time_step();
      b.particleCount = x.particle_count();
      b.cellCount = x.cell_count();
      b.minParticleDiameter = x.min_particle_diameter();
      b.minParticleDensity = x.min_particle_density();
      for (const auto& n : x.probe_names()) b.probeNames.push_back(n);
      if (x.probe_positions_size() != 3 * x.probe_names_size())
        r.fail("probe_positions needs 3 values per probe name");
      for (int i = 0; i < x.probe_names_size(); ++i)
        b.probePositions.emplace_back(x.probe_positions(3 * i), x.probe_positions(3 * i + 1),
                                      x.probe_positions(3 * i + 2));
      if (!(b.stableTimeStep > 0) || !std::isfinite(b.stableTimeStep))
        r.fail("stable_time_step must be positive and finite, got " +
               std::to_string(b.stableTimeStep));
      m.body = b;
      break;
    }
    case pb::Envelope::kTimeStep: {
      r.setKind("TimeStep");
      const auto& x = env.time_step();
      m.body = TimeStep{x.dem_time_step(), x.cfd_time_step(), x.coupling_interval(),
                        x.dem_substeps()};
      break;
    }
    case pb::Envelope::kAck:
      m.body = Ack{};
      break;
    case pb::Envelope::kAdvance: {
      r.setKind("Advance");
      const auto& x = env.advance();
      Advance b;
      b.stage = static_cast<Stage>(x.stage());
      b.targetTime = x.target_time();
      b.inletVelocity = x.inlet_velocity();
      b.newStage = x.new_stage();
      if (x.has_load_factor()) {
        if (!(x.load_factor() >= 0.0 && x.load_factor() <= 1.0))
          r.fail("Advance load_factor is " + std::to_string(x.load_factor()) +
                 ", expected a value in [0, 1]");
        b.loadFactor = x.load_factor();
      }
      if (x.has_want_state()) b.wantState = x.want_state();
      if (r.has("porosity") && ctx.keepParticleFrames)
        b.particleFrames = keepParticles(r);
      else if (r.has("porosity"))
        b.particles = readParticles(r);
      if (r.has("force_id")) b.forces = readForces(r);
      if (r.has("flow_velocity")) b.flow = readFlow(r);
      m.body = std::move(b);
      break;
    }
    case pb::Envelope::kAdvanceReply: {
      r.setKind("AdvanceReply");
      const auto& x = env.advance_reply();
      AdvanceReply b;
      b.stage = static_cast<Stage>(x.stage());
      b.reachedTime = x.reached_time();
      b.iterations = x.iterations();
      b.residual = x.residual();
      b.maxVelocity = x.max_velocity();
      b.warnings = x.warnings();
      b.stableTimeStep = x.stable_time_step();
      b.kineticEnergy = x.kinetic_energy();
      b.computeSeconds = x.compute_seconds();
      if (x.has_momentum_residual()) b.momentumResidual = x.momentum_residual();
      // The arrays first: a non-finite state is then reported naming its particle or cell.
      if (r.has("porosity") && ctx.keepParticleFrames)
        b.particleFrames = keepParticles(r);
      else if (r.has("porosity"))
        b.particles = readParticles(r);
      if (!std::isfinite(b.residual) || !std::isfinite(b.maxVelocity) ||
          !std::isfinite(b.kineticEnergy) || !std::isfinite(b.momentumResidual.value_or(0.0)))
        throw numericalError("non-finite residual, velocity or kinetic energy reported by " +
                             ctx.peer + " at simulated time t = " + std::to_string(m.header.time) +
                             " s");
      if (r.has("force_id")) b.forces = readForces(r);
      if (r.has("flow_velocity")) b.flow = readFlow(r);
      if (r.has("probe_velocity")) b.probes = readProbes(r);
      m.body = std::move(b);
      break;
    }
    case pb::Envelope::kOutputRequest:
      m.body = OutputRequest{env.output_request().index()};
      break;
    case pb::Envelope::kOutputReply: {
      r.setKind("OutputReply");
      OutputReply b;
      b.index = env.output_reply().index();
      for (const auto& a : env.arrays()) {
        if (a.name().rfind("out:", 0) != 0) r.fail("output array '" + a.name() + "' lacks 'out:'");
        NamedArray na;
        na.name = a.name().substr(4);
        na.unit = a.unit();
        na.location = a.location();
        for (auto s : a.shape()) na.shape.push_back(s);
        const std::size_t cols = na.shape.size() > 1 ? na.shape[1] : 1;
        if (na.shape.size() > 2 || na.shape.empty()) r.fail("output array '" + na.name + "' must be 1-D or 2-D");
        if (cols == 0) r.fail("output array '" + na.name + "' has shape [n, 0], expected at least one column");
        if (a.dtype() == pb::DTYPE_UINT64)
          na.ids = r.ids(a.name(), std::string::npos);
        else
          na.values = r.doubles(a.name(), cols, std::string::npos, na.location == "cell");
        b.arrays.push_back(std::move(na));
      }
      m.body = std::move(b);
      break;
    }
    case pb::Envelope::kCheckpointRequest:
      m.body = CheckpointRequest{env.checkpoint_request().tag()};
      break;
    case pb::Envelope::kCheckpointReply: {
      r.setKind("CheckpointReply");
      CheckpointReply b{env.checkpoint_reply().tag(), env.checkpoint_reply().format(), {}};
      b.state = r.bytes("state");
      m.body = std::move(b);
      break;
    }
    case pb::Envelope::kRestartRequest: {
      r.setKind("RestartRequest");
      RestartRequest b{env.restart_request().tag(), {}};
      b.state = r.bytes("state");
      m.body = std::move(b);
      break;
    }
    case pb::Envelope::kHeartbeat:
      m.body = Heartbeat{env.heartbeat().busy_seconds()};
      break;
    case pb::Envelope::kShutdown:
      m.body = Shutdown{env.shutdown().reason()};
      break;
    case pb::Envelope::kError:
      m.body = ErrorMsg{env.error().code(), env.error().text(), env.error().origin()};
      break;
    default:
      throw peerError("malformed message from " + ctx.peer + ": unknown message type " +
                      std::to_string(static_cast<int>(env.body_case())));
  }
  return m;
}

// ---------------------------------------------------------------- ParticleFrames
ParticleFrames::ParticleFrames(std::shared_ptr<const detail::FrameSet> frames)
    : frames_(std::move(frames)) {
  if (!frames_) throw Error(ExitCode::Internal, "ParticleFrames made without frames");
}
std::size_t ParticleFrames::size() const { return frames_->particles; }
std::size_t ParticleFrames::cellCount() const { return frames_->cells; }

ParticleData ParticleFrames::toData() const {
  pb::Envelope env;
  Writer w(env);
  forwardParticles(w, *this);
  auto frames = w.finish();
  DecodeContext ctx;  // a copy: the frames were checked when they arrived
  ctx.peer = "forwarded particle frames";
  ctx.checkFinite = false;
  Reader r(env, frames, ctx, 0.0);
  return readParticles(r);
}

ParticleFrames ParticleFrames::fromData(const ParticleData& p) {
  pb::Envelope env;
  Writer w(env);
  writeParticles(w, p);
  auto frames = w.finish();
  DecodeContext ctx;
  ctx.peer = "a saved particle state";
  Reader r(env, frames, ctx, 0.0);
  return keepParticles(r);
}

std::string encodePackedDoubles(const std::vector<double>& values) {
  pb::Envelope env;  // reuse: a packed repeated double lives in Grid.origin for the benchmark
  auto* g = env.mutable_setup()->mutable_grid();
  g->mutable_origin()->Reserve(static_cast<int>(values.size()));
  for (double v : values) g->add_origin(v);
  std::string s;
  env.SerializeToString(&s);
  return s;
}
std::vector<double> decodePackedDoubles(const std::string& bytes) {
  pb::Envelope env;
  env.ParseFromString(bytes);
  const auto& o = env.setup().grid().origin();
  return std::vector<double>(o.begin(), o.end());
}

}  // namespace armorflow::wire
