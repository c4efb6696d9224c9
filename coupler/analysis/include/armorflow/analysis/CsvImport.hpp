#pragma once
// CSV import of measured data (docs/measured-data.md "CSV"). One file per record kind; the first
// line that is not a comment is the header naming each column and its unit, "x [m]"; comment
// lines "# key: value" give the kind, a default case, the source and, for height differences,
// the grid spacing ("# spacing [mm]: 5"). Units are converted to SI (m, cm, mm; m/s, cm/s, mm/s;
// s, ms); any other unit, an unknown or missing column, a value that is not a number, NaN, a
// negative uncertainty, a non-monotonic time or a point off the stated grid is refused with
// the file, line, column, value and reason.
#include <string>
#include <vector>

#include "armorflow/analysis/MeasuredData.hpp"

namespace armorflow::analysis {

// Reads and checks several CSV files into one data set (checked as a whole as well: no record
// may appear twice). Throws Error(Config) for bad content, Error(Io) for an unreadable file.
MeasuredData importCsv(const std::vector<std::string>& paths);

}  // namespace armorflow::analysis
