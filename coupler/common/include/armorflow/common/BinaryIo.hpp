#pragma once
// Raw binary fields of ArmorFlow's own state files (DEM scene state, DEM service state, the
// revetment build cache, the CFD checkpoint): trivially copyable values in the host's byte order
// (the files are for the same build on the same kind of machine; each file starts with a magic,
// a version and, where it matters, a byte-order mark), and length-prefixed double arrays. Reads
// say whether the stream had the bytes; each file's reader turns a short read into its own error
// naming the file or peer.
#include <cstdint>
#include <istream>
#include <ostream>
#include <type_traits>
#include <vector>

namespace armorflow::binary {

template <class T>
void put(std::ostream& o, const T& v) {
  static_assert(std::is_trivially_copyable_v<T>, "raw binary fields must be trivially copyable");
  o.write(reinterpret_cast<const char*>(&v), sizeof(T));
}

// False when the stream ended (or failed) before sizeof(T) bytes; v is then value-initialised.
template <class T>
[[nodiscard]] bool read(std::istream& in, T& v) {
  static_assert(std::is_trivially_copyable_v<T>, "raw binary fields must be trivially copyable");
  v = T{};
  in.read(reinterpret_cast<char*>(&v), sizeof(T));
  return static_cast<bool>(in);
}

// A uint64 count, then the doubles.
inline void putDoubles(std::ostream& o, const double* p, std::size_t n) {
  put(o, static_cast<std::uint64_t>(n));
  o.write(reinterpret_cast<const char*>(p), static_cast<std::streamsize>(n * sizeof(double)));
}
inline void putDoubles(std::ostream& o, const std::vector<double>& v) {
  putDoubles(o, v.data(), v.size());
}

// Reads what putDoubles wrote. False when the stream is short or the count exceeds maxCount
// (a damaged file must not make us allocate terabytes); v then holds what was read, if anything.
[[nodiscard]] inline bool readDoubles(std::istream& in, std::vector<double>& v,
                                      std::uint64_t maxCount = (1ULL << 34)) {
  std::uint64_t n = 0;
  if (!read(in, n) || n > maxCount) return false;
  v.resize(static_cast<std::size_t>(n));
  in.read(reinterpret_cast<char*>(v.data()), static_cast<std::streamsize>(n * sizeof(double)));
  return static_cast<bool>(in);
}

}  // namespace armorflow::binary
