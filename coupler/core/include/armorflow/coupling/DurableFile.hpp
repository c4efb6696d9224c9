#pragma once
// Crash-safe file replacement. A file is written under a temporary name (PATH.part), flushed to
// the disk (fsync), renamed over PATH (atomic on POSIX file systems) and the directory entry is
// flushed too (fsync of the directory). A reader therefore sees either the old or the new file,
// never a half-written one, after a kill -9 of the writer or a crash of the machine.
// docs/checkpoint.md, docs/output.md.
#include <cstdint>
#include <string>
#include <string_view>

#include "armorflow/common/FileBytes.hpp"

namespace armorflow::coupling {

// The temporary name used for `path` while it is written ("results.h5" -> "results.h5.part").
std::string partName(const std::string& path);
// fsync of a file or a directory; throws Error(Io) naming the path and errno.
void fsyncPath(const std::string& path);
// fsync(tmp), rename(tmp, path), fsync(directory of path).
void commitFile(const std::string& tmp, const std::string& path);
// Writes `bytes` to partName(path) and commits it.
void writeFileDurably(const std::string& path, std::string_view bytes);
// The whole file as bytes; throws Error(Io) naming the path (armorflow/common/FileBytes.hpp).
using ::armorflow::readWholeFile;
// CRC-32 (zlib, ISO 3309 polynomial) of the bytes.
std::uint32_t crc32Of(std::string_view bytes);

}  // namespace armorflow::coupling
