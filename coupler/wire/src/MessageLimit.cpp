#include "armorflow/wire/MessageLimit.hpp"

#include <algorithm>
#include <limits>

namespace armorflow::wire {

std::uint64_t expectedFrameBytes(std::uint64_t cells, std::uint64_t particles) {
  // Saturating: the counts may come from a peer.
  constexpr std::uint64_t kMax = std::numeric_limits<std::uint64_t>::max();
  if (cells > kMax / 512 || particles > kMax / 4096) return kMax;
  return 256 * cells + 2048 * particles;
}

std::int64_t frameLimit(std::uint64_t cells, std::uint64_t particles) {
  constexpr std::uint64_t kFloor = 64ULL << 20;
  constexpr auto kMaxLimit = static_cast<std::uint64_t>(std::numeric_limits<std::int64_t>::max());
  const std::uint64_t bytes = expectedFrameBytes(cells, particles);
  const std::uint64_t twice = bytes > kMaxLimit / 2 ? kMaxLimit : 2 * bytes;
  return static_cast<std::int64_t>(std::max(kFloor, twice));
}

}  // namespace armorflow::wire
