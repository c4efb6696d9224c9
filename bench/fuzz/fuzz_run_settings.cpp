// libFuzzer harness: a whole run configuration as `armorflow check` reads it: the loader, the
// full run schema and then readRunSettings() with its checks across keys and the engines' own
// reading of their sections (dem, cfd, coupling.forces). Input as for fuzz_config (FuzzInput.hpp).
// A load must succeed or throw armorflow::Error with ExitCode::Config; anything else is a crash.
#include <cstdint>
#include <cstdlib>

#include "FuzzInput.hpp"
#include "armorflow/common/Config.hpp"
#include "armorflow/common/Error.hpp"
#include "armorflow/coupling/RunSettings.hpp"

using namespace armorflow;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  try {
    const config::Document doc = fuzz::loadConfigInput(data, size);
    const coupling::RunSettings s = coupling::readRunSettings(doc);
    (void)s.plannedEndTime();
  } catch (const Error& e) {
    if (e.code() != ExitCode::Config) std::abort();
  }
  return 0;
}
