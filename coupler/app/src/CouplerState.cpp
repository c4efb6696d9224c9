#include "CouplerState.hpp"

#include <algorithm>
#include <cstring>
#include <type_traits>

#include "armorflow/common/Error.hpp"

namespace armorflow::coupler {
namespace {

constexpr char kMagic[8] = {'A', 'F', 'C', 'P', 'L', 'S', 'T', '\0'};
constexpr std::uint32_t kVersion = 3;  // 2: exchangeSeconds; 3: requests sent ahead
constexpr std::uint32_t kByteOrder = 0x01020304;

template <class IO>
void members(IO& io, wire::ParticleData& p) {
  io(p.porosity), io(p.solidVelocity), io(p.id), io(p.position), io(p.velocity);
  io(p.angularVelocity), io(p.volume), io(p.diameter), io(p.density);
}
template <class IO>
void members(IO& io, wire::ForceData& f) {
  io(f.id), io(f.total), io(f.drag), io(f.pressureGradient), io(f.buoyancy), io(f.extension);
  io(f.torque);
}
template <class IO>
void members(IO& io, coupling::PreflowMonitor::State& m) {
  io(m.start), io(m.history), io(m.reason), io(m.lastChange);
}

class Writer {
 public:
  template <class T>
  void operator()(const T& v) {
    if constexpr (std::is_enum_v<T>) {
      (*this)(static_cast<std::int32_t>(v));
    } else {
      static_assert(std::is_trivially_copyable_v<T>);
      out_.append(reinterpret_cast<const char*>(&v), sizeof(T));
    }
  }
  void operator()(const std::string& s) {
    (*this)(static_cast<std::uint64_t>(s.size()));
    out_ += s;
  }
  template <class T>
  void operator()(const std::vector<T>& v) {
    (*this)(static_cast<std::uint64_t>(v.size()));
    if constexpr (std::is_arithmetic_v<T>) {
      out_.append(reinterpret_cast<const char*>(v.data()), v.size() * sizeof(T));
    } else {
      for (const auto& x : v) (*this)(x);
    }
  }
  void operator()(const Vec3& x) { out_.append(reinterpret_cast<const char*>(x.data()), 3 * sizeof(double)); }
  template <class A, class B>
  void operator()(const std::pair<A, B>& p) {
    (*this)(p.first);
    (*this)(p.second);
  }
  template <class T>
  void operator()(const std::optional<T>& o) {
    (*this)(static_cast<std::uint8_t>(o ? 1 : 0));
    if (o) members(*this, const_cast<T&>(*o));  // members() only reads through a Writer
  }
  std::string take() { return std::move(out_); }

 private:
  std::string out_;
};

class Reader {
 public:
  Reader(const std::string& in, const std::string& file) : in_(in), file_(file) {}
  template <class T>
  void operator()(T& v) {
    if constexpr (std::is_enum_v<T>) {
      std::int32_t i = 0;
      (*this)(i);
      v = static_cast<T>(i);
    } else {
      static_assert(std::is_trivially_copyable_v<T>);
      need(sizeof(T));
      std::memcpy(&v, in_.data() + pos_, sizeof(T));
      pos_ += sizeof(T);
    }
  }
  void operator()(std::string& s) {
    const auto n = count(1);
    s.assign(in_.data() + pos_, n);
    pos_ += n;
  }
  template <class T>
  void operator()(std::vector<T>& v) {
    if constexpr (std::is_arithmetic_v<T>) {
      const auto n = count(sizeof(T));
      v.resize(n);
      if (n) std::memcpy(v.data(), in_.data() + pos_, n * sizeof(T));
      pos_ += n * sizeof(T);
    } else {
      v.resize(count(1));
      for (auto& x : v) (*this)(x);
    }
  }
  void operator()(Vec3& x) {
    need(3 * sizeof(double));
    std::memcpy(x.data(), in_.data() + pos_, 3 * sizeof(double));
    pos_ += 3 * sizeof(double);
  }
  template <class A, class B>
  void operator()(std::pair<A, B>& p) {
    (*this)(p.first);
    (*this)(p.second);
  }
  template <class T>
  void operator()(std::optional<T>& o) {
    std::uint8_t has = 0;
    (*this)(has);
    if (has > 1) fail("malformed coupler state (optional flag " + std::to_string(has) + ")");
    o.reset();
    if (has) members(*this, o.emplace());
  }
  void finish() const {
    if (pos_ != in_.size())
      fail(std::to_string(in_.size() - pos_) + " bytes after the end of the coupler state");
  }
  [[noreturn]] void fail(const std::string& why) const { throw ioError(file_ + ": " + why); }

 private:
  std::size_t count(std::size_t elem) {
    std::uint64_t n = 0;
    (*this)(n);
    if (n > (in_.size() - pos_) / elem) fail("truncated coupler state");
    return static_cast<std::size_t>(n);
  }
  void need(std::size_t n) const {
    if (in_.size() - pos_ < n) fail("truncated coupler state");
  }
  const std::string& in_;
  const std::string& file_;
  std::size_t pos_ = 0;
};

// The field order, in one place for both directions (S is CouplerState or const CouplerState).
// Version 1 had no exchangeSeconds, versions 1-2 no counts of requests sent ahead (read as 0).
template <class IO, class S>
void allFields(IO& io, S& s, std::uint32_t version) {
  io(s.configCrc);
  io(s.demTimeStep), io(s.cfdTimeStep), io(s.interval), io(s.substeps);
  io(s.time), io(s.step), io(s.nextOutput), io(s.nextCheckpoint), io(s.outputIndex);
  io(s.flowStep), io(s.phase), io(s.phaseStart), io(s.phaseSteps), io(s.monitor);
  io(s.cfdStableTimeStep), io(s.cfdResidual), io(s.cfdMaxVelocity), io(s.cfdIterations);
  io(s.demStableTimeStep), io(s.demKineticEnergy), io(s.stage), io(s.inlet);
  io(s.wallSeconds), io(s.demSeconds), io(s.cfdSeconds), io(s.demCompute), io(s.cfdCompute);
  if (version >= 2) io(s.exchangeSeconds);
  if (version >= 3) io(s.demRequestsSentAhead), io(s.cfdRequestsSentAhead);
  io(s.output.seriesRows), io(s.output.probeRows), io(s.output.snapshots);
  io(s.demState), io(s.forces);
}

}  // namespace

std::string CouplerState::serialize() const {
  Writer w;
  for (char c : kMagic) w(c);
  w(kVersion), w(kByteOrder), w(static_cast<std::uint32_t>(sizeof(double)));
  allFields(w, *this, kVersion);
  return w.take();
}

CouplerState CouplerState::parse(const std::string& bytes, const std::string& file) {
  Reader r(bytes, file);
  char magic[8];
  for (char& c : magic) r(c);
  if (std::memcmp(magic, kMagic, 8) != 0) r.fail("not an ArmorFlow coupler state (bad magic)");
  std::uint32_t version = 0, order = 0, dsize = 0;
  r(version), r(order), r(dsize);
  if (version < 1 || version > kVersion)
    r.fail("coupler state version " + std::to_string(version) +
           ", this build reads versions 1 to " + std::to_string(kVersion));
  if (order != kByteOrder || dsize != sizeof(double))
    r.fail("written on a machine with another byte order or double size");
  CouplerState s;
  allFields(r, s, version);
  r.finish();
  // Version 1 counted the exchange as the coupled requests' wall minus both solvers' compute.
  if (version == 1)
    s.exchangeSeconds = std::max(0.0, s.demSeconds + s.cfdSeconds - s.demCompute - s.cfdCompute);
  return s;
}

const char* phaseName(Phase p) {
  switch (p) {
    case Phase::PreFlow: return "pre-flow";
    case Phase::OneWay: return "one-way";
    case Phase::TwoWay: return "two-way";
    case Phase::Settle: return "settle";
    case Phase::End: return "end of flow step";
  }
  return "?";
}

}  // namespace armorflow::coupler
