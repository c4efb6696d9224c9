#pragma once
// The JSON values that the analysis reports write (calibration.json, report.json): one writer,
// so that strings, numbers and metrics read the same in both. Layout (lines, indentation) stays
// with each report; these are the pieces.
#include <optional>
#include <string>
#include <vector>

#include "armorflow/analysis/Comparison.hpp"

namespace armorflow::analysis {

// A JSON string literal: quotes, backslash, control characters escaped (RFC 8259).
std::string json(const std::string& s);
std::string json(const char* s);
// A number in the shortest form that reads back exactly; null when not finite.
std::string json(double v);
std::string json(const std::optional<double>& v);  // null when absent
std::string jsonBool(bool v);

// The metrics per quantity: {"name": {"unit", "n", "bias", "rmse", "bias_sigma", "rmse_sigma",
// "chi2"}, ...}, on one line, or with `indent` one quantity per line below that indentation.
std::string metricsJson(const std::vector<Metrics>& ms);
std::string metricsJson(const std::vector<Metrics>& ms, const std::string& indent);

// Writes `text` to PATH.tmp and renames it to `path`, so that a reader never sees half a report.
// Error(Io) naming the file when it cannot.
void writeJsonFile(const std::string& path, const std::string& text);

}  // namespace armorflow::analysis
