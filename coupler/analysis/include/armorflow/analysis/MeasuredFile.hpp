#pragma once
// The measured-data file: HDF5, root attributes format = "armorflow-measured", version = 1
// (docs/measured-data.md has the layout). Reading checks the format and version, that every
// required dataset is there, every dataset's unit attribute and shape, and then every value
// (MeasuredData.hpp validate); anything wrong is refused before any work, naming the file, the
// group path, the value and the reason.
#include <string>

#include "armorflow/analysis/MeasuredData.hpp"

namespace armorflow::analysis {

// Validates `d`, then writes it to `path` (through a temporary file renamed into place).
// Throws Error(Config) for invalid data, Error(Io) if the file cannot be written.
void writeMeasured(const MeasuredData& d, const std::string& path);

// Reads and checks a file. Error(Io): missing or not HDF5; Error(Config): anything else.
MeasuredData readMeasured(const std::string& path);

}  // namespace armorflow::analysis
