#include "JsonText.hpp"

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "armorflow/analysis/ParameterSpace.hpp"
#include "armorflow/common/Error.hpp"

namespace armorflow::analysis {
namespace {

std::string metricsEntry(const Metrics& m) {
  std::ostringstream o;
  o << json(quantityName(m.quantity)) << ": {\"unit\": " << json(quantityUnit(m.quantity))
    << ", \"n\": " << m.n << ", \"bias\": " << json(m.bias) << ", \"rmse\": " << json(m.rmse)
    << ", \"bias_sigma\": " << json(m.biasSigma) << ", \"rmse_sigma\": " << json(m.rmseSigma)
    << ", \"chi2\": " << json(m.chi2) << "}";
  return o.str();
}

}  // namespace

std::string json(const std::string& s) {
  std::string o = "\"";
  for (char c : s) {
    switch (c) {
      case '"':
        o += "\\\"";
        break;
      case '\\':
        o += "\\\\";
        break;
      case '\n':
        o += "\\n";
        break;
      case '\t':
        o += "\\t";
        break;
      default:
        if (static_cast<unsigned char>(c) < 0x20) {
          char b[8];
          std::snprintf(b, sizeof b, "\\u%04x", c);
          o += b;
        } else {
          o += c;
        }
    }
  }
  return o + "\"";
}

std::string json(const char* s) { return json(std::string(s)); }

std::string json(double v) { return std::isfinite(v) ? exactText(v) : "null"; }

std::string json(const std::optional<double>& v) { return v ? json(*v) : "null"; }

std::string jsonBool(bool v) { return v ? "true" : "false"; }

std::string metricsJson(const std::vector<Metrics>& ms) {
  std::ostringstream o;
  o << "{";
  for (std::size_t i = 0; i < ms.size(); ++i) o << (i ? ", " : "") << metricsEntry(ms[i]);
  o << "}";
  return o.str();
}

std::string metricsJson(const std::vector<Metrics>& ms, const std::string& indent) {
  std::ostringstream o;
  o << "{";
  for (std::size_t i = 0; i < ms.size(); ++i)
    o << (i ? "," : "") << "\n" << indent << "  " << metricsEntry(ms[i]);
  o << (ms.empty() ? "" : "\n" + indent) << "}";
  return o.str();
}

void writeJsonFile(const std::string& path, const std::string& text) {
  const std::string tmp = path + ".tmp";
  {
    std::ofstream out(tmp);
    out << text;
    if (!out) throw ioError("cannot write " + tmp);
  }
  std::error_code ec;
  std::filesystem::rename(tmp, path, ec);
  if (ec) throw ioError("cannot rename " + tmp + " to " + path + ": " + ec.message());
}

}  // namespace armorflow::analysis
