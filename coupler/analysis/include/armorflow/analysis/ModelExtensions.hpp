#pragma once
// The catalogue of candidate model extensions that the diagnosis tries (docs/diagnosis.md):
// each is a documented physics option of the engines, set through existing config keys, with
// zero or one parameter — or a non-physical cause, a bias of the instrument, applied to the
// simulated values without a run. One checked-in table (ModelExtensions.cpp), one row per
// family; a family expands into the candidates that make sense for a given config (e.g. one per
// drag law other than the configured one, one per wall face for the roughness).
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "armorflow/analysis/Comparison.hpp"
#include "armorflow/analysis/MeasuredData.hpp"
#include "armorflow/common/Config.hpp"

namespace armorflow::analysis {

struct ExtensionParameter {
  std::string key;  // the config key the value goes into (instrument: "gain b" ...)
  std::string unit;
  double lower = 0, upper = 0;    // bounds of the fit
  std::optional<double> neutral;  // value at which the extended model is the baseline (nested);
                                  // none: a switch that changes the model at every value
  double start = 0;               // the screening value
  double step = 0;                // not nested: the second screening point is start + step
};

enum class ExtensionKind {
  ModelOption,  // config keys of the engines; every evaluation is a model run
  Instrument,   // measured = f(simulated, b): fitted without any run
};

struct Candidate {
  std::string name;     // "added_mass", "drag_law=stokes", "roughness.zmin", ...
  std::string family;   // the registry row it comes from
  std::string summary;  // one line: what it changes, with its reference
  ExtensionKind kind = ExtensionKind::ModelOption;
  std::vector<std::string> keys;  // the config keys it sets
  std::string cause;              // reported as the cause: the parameter's key, else the switch key
  std::optional<ExtensionParameter> parameter;  // none: a switch without a parameter
  std::vector<RecordKind> affects;              // record kinds it can change
  std::string notApplicable;                    // why it cannot act in this config ("" = it can)
  // ModelOption: the config with the extension at `value` (ignored without a parameter).
  std::function<config::Document(const config::Document& base, double value)> apply;
  // Instrument: what the instrument reads for a simulated value of quantity q at parameter b
  // (quantities it does not affect pass unchanged).
  std::function<double(Quantity q, double simulated, double b)> transform;

  bool hasParameter() const { return parameter.has_value(); }
  bool nested() const { return parameter && parameter->neutral.has_value(); }
  // Degrees of freedom for the tests and information criteria: the parameter, plus one for a
  // discrete switch that the baseline is not a special case of (a conservative count).
  int degreesOfFreedom() const { return (hasParameter() ? 1 : 0) + (nested() ? 0 : 1); }
  bool affectsKind(RecordKind k) const;
};

// One row of the registry.
struct ExtensionFamily {
  std::string name;
  std::string keys;       // the config keys it sets (text for the table)
  std::string parameter;  // its parameter and bounds, or "none (switch)"
  std::string affects;    // the records it acts on (text)
  std::string doc;        // what it is, with the reference
  std::function<std::vector<Candidate>(const config::Document& base)> expand;
};

const std::vector<ExtensionFamily>& extensionRegistry();

// Every candidate for `base`, in registry order (those that cannot act carry notApplicable).
std::vector<Candidate> candidatesFor(const config::Document& base);

// The candidate called `name`, or nullptr.
const Candidate* findCandidate(const std::vector<Candidate>& all, const std::string& name);

// Comma-separated names of the candidates (for messages).
std::string candidateNames(const std::vector<Candidate>& all);

// The registry as a Markdown table (docs/diagnosis.md, `armorflow diagnose --list`).
std::string catalogueMarkdown();

}  // namespace armorflow::analysis
