#pragma once
// When the engine's loops go parallel.
#include <cstddef>

namespace armorflow::dem {

// Below this many items (balls or bodies) a loop runs on one thread: a parallel region costs
// microseconds, and on a shared, oversubscribed machine a barrier can wait for a whole scheduler
// time slice. Results do not depend on the thread count, so this changes only speed.
inline constexpr std::size_t kMinParallelItems = 4096;

}  // namespace armorflow::dem
