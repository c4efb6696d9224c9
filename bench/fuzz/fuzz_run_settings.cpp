// libFuzzer harness: a whole run configuration as `armorflow check` reads it: the loader, the
// full run schema and then readRunSettings() with its checks across keys and the engines' own
// reading of their sections (dem, cfd, coupling.forces). Input as for fuzz_config (FuzzInput.hpp).
// A load must succeed or throw armorflow::Error with ExitCode::Config; anything else is a crash.
// About 100 times slower per input than fuzz_config (every call builds the schemas again).
#include <cstdint>
#include <cstdlib>
#include <string>
#include <vector>

#include "armorflow/common/Config.hpp"
#include "armorflow/common/Error.hpp"
#include "armorflow/coupling/RunSettings.hpp"

using namespace armorflow;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  std::vector<std::string> parts(1);
  for (std::size_t i = 0; i < size; ++i) {
    if (data[i] == 0)
      parts.emplace_back();
    else
      parts.back() += static_cast<char>(data[i]);
  }
  const std::vector<std::string> overrides(parts.begin() + 1, parts.end());
  try {
    const auto doc = config::Document::fromString(parts[0], "fuzz.yaml", overrides);
    (void)doc.dump();
    const coupling::RunSettings s = coupling::readRunSettings(doc);
    (void)s.plannedEndTime();
  } catch (const Error& e) {
    if (e.code() != ExitCode::Config) std::abort();
  }
  return 0;
}
