#include "armorflow/common/Memory.hpp"

#include <malloc.h>

namespace armorflow {
void keepFreedMemoryForReuse() {
  mallopt(M_MMAP_MAX, 0);                 // large blocks from the heap, not fresh mmaps
  mallopt(M_TRIM_THRESHOLD, 1 << 30);     // do not give the heap top back below 1 GiB
  mallopt(M_TOP_PAD, 64 << 20);           // grow the heap in 64 MiB steps
}
}  // namespace armorflow
