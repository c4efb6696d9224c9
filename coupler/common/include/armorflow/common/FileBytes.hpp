#pragma once
// A whole file as bytes, for the readers of ArmorFlow's own files and for hashing a file
// (the revetment build cache keys the DEM binary by its bytes).
#include <string>

namespace armorflow {

// The whole file as bytes; throws Error(Io) naming the path.
std::string readWholeFile(const std::string& path);

}  // namespace armorflow
