#pragma once
// Numeric config keys that a calibration (or a synthetic data set, or later a diagnosis) varies.
// A key is any number key of the run schema (`armorflow schema`), written as a dotted path; an
// item of a list is addressed with an index: "flow.steps[1].velocity" (0-based). Keys and
// bounds are checked against the schema before anything runs.
#include <string>
#include <vector>

#include "armorflow/common/Config.hpp"

namespace armorflow::analysis {

struct Parameter {
  std::string key;
  double lower = 0, upper = 0;  // bounds of the fit
  double start = 0;             // the config's value (or the schema default)
  double schemaMin = 0, schemaMax = 0;
  std::string unit;
};

// "KEY=LO:HI" -> key and bounds (not yet checked against the schema). Error(Usage) on syntax.
Parameter parseParameter(const std::string& text);

// Checks the key against the schema of `doc`: declared, a number (not an integer, boolean...),
// bounds finite, lower < upper, both within the schema's range, the start value within the
// bounds. Fills start, schema range and unit. Error(Config) naming the key, value and range.
void checkParameter(Parameter& p, const config::Document& doc);

// Checks a single value for a key (synthetic data: --effect KEY --magnitude X).
Parameter checkValue(const std::string& key, double value, const config::Document& doc);

// The value of a key in the document (the schema default if absent). Error(Config) if neither.
double valueOf(const config::Document& doc, const std::string& key);

// A new document (deep copy of `base`) with the keys set to `values`.
config::Document withValues(const config::Document& base, const std::vector<std::string>& keys,
                            const std::vector<double>& values);

// Shortest decimal text that reads back as the same double.
std::string exactText(double v);

}  // namespace armorflow::analysis
