#pragma once
// How large a frame (one ZeroMQ message part) a run may carry, from its sizes. Both ends set
// ZMQ_MAXMSGSIZE from frameLimit() before they bind or connect (libzmq copies the option into a
// connection when it is made: it cannot be raised or lowered afterwards), so a larger frame is
// refused before it is allocated and the connection dropped. After the hand-shake, when the real
// counts are known (RunSetup's grid, SetupReply's particle count), each end checks that
// expectedFrameBytes() still fits the limit it was started with and refuses the run otherwise,
// naming the option to raise (docs/protocol.md "Message size").
#include <cstdint>

namespace armorflow::wire {

// The largest frame the protocol sends for `cells` grid cells and `particles` bodies, bytes:
// the solver states of CheckpointReply / RestartRequest dominate (the CFD's ~20 doubles per cell
// on the staggered grid, with 256 B per cell allowed; the DEM's bodies, balls and contact
// histories, 2 KiB per body allowed); per-cell and per-particle arrays are at most 32 B per item.
std::uint64_t expectedFrameBytes(std::uint64_t cells, std::uint64_t particles);
// The limit to configure: twice expectedFrameBytes(), at least 64 MiB.
std::int64_t frameLimit(std::uint64_t cells, std::uint64_t particles);

// The particle count assumed before the DEM has reported its own (the coupler connects first).
inline constexpr std::uint64_t kAssumedParticles = 100000;

}  // namespace armorflow::wire
