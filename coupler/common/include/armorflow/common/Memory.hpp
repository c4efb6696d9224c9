#pragma once
namespace armorflow {
// Keeps freed heap memory in the process for reuse instead of returning it to the kernel.
// Exchange buffers of the same sizes are allocated every coupling step; on virtual machines a
// first touch of a fresh page costs 20-40 us, which made a 1e4-particle exchange 37-115x slower
// than with reused memory (bench/transport/README.md). Call once at the start of main().
void keepFreedMemoryForReuse();
}  // namespace armorflow
