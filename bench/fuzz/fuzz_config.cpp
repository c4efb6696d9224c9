// libFuzzer harness: the config loader (coupler/common Config.hpp: YAML text and --set
// overrides) and schema validation against the full run schema of coupler/core, engine sections
// included (both variants: services.cfd.solver armorflow and external). The input is the
// document text; NUL bytes separate it from --set overrides ("key=value") that follow
// (FuzzInput.hpp). Loading and validation must succeed or throw armorflow::Error with
// ExitCode::Config; a document without issues must then read every declared key with its type.
// Anything else is a crash. The schemas are the shared ones readRunSettings() uses
// (fuzz_run_settings covers readRunSettings() itself).
#include <cstdint>
#include <cstdlib>

#include "FuzzInput.hpp"
#include "armorflow/common/Config.hpp"
#include "armorflow/common/Error.hpp"
#include "armorflow/coupling/RunSettings.hpp"

using namespace armorflow;

namespace {
void readEveryKey(const config::Config& c, const config::Schema& s) {
  for (const auto& k : s.keys()) {
    (void)c.has(k.key);
    (void)c.where(k.key);
    switch (k.type) {
      case config::Type::Number: (void)c.number(k.key); break;
      case config::Type::Integer: (void)c.integer(k.key); break;
      case config::Type::Boolean: (void)c.boolean(k.key); break;
      case config::Type::String:
      case config::Type::Choice: (void)c.string(k.key); break;
      case config::Type::Vector3: (void)c.vector3(k.key); break;
      case config::Type::NumberList: (void)c.numberList(k.key); break;
      case config::Type::List:
        // Each field present in an item, as the engines read them (config::item*).
        for (const auto& item : c.listItems(k.key))
          for (const auto& f : k.item->keys()) {
            if (!item[f.key] || item[f.key].IsNull()) continue;
            switch (f.type) {
              case config::Type::Number:
              case config::Type::Integer: (void)config::itemNumber(item, f.key); break;
              case config::Type::String:
              case config::Type::Choice: (void)config::itemString(item, f.key); break;
              case config::Type::Vector3: (void)config::itemVector3(item, f.key); break;
              case config::Type::NumberList: (void)config::itemNumberList(item, f.key); break;
              default: break;
            }
          }
        break;
      case config::Type::Map: (void)c.node(k.key); break;
    }
  }
}
}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  try {
    const config::Document doc = fuzz::loadConfigInput(data, size);
    const YAML::Node solver = doc.at("services.cfd.solver");
    const bool external = solver && solver.IsScalar() && solver.Scalar() == "external";
    const config::Schema& schema = coupling::sharedRunSchema(external ? "external" : "armorflow");
    const auto issues = config::validate(doc, schema);
    for (const auto& i : issues)
      if (i.message.empty()) std::abort();
    if (issues.empty()) readEveryKey(config::Config(doc, schema), schema);
    config::validateOrThrow(doc, schema);
  } catch (const Error& e) {
    if (e.code() != ExitCode::Config) std::abort();
  }
  return 0;
}
