// Builds the revetment of a run config's DEM section alone (placement, compaction, settling) and
// prints what the run would start from: stones, balls, layer porosity (inner and full thickness),
// mean layer thickness, settling time and the wall time. Used to tune the builder's settling and
// compaction keys before a coupled run (docs/revetment.md, "Layer porosity").
//
//   bench_revetment configs/flume/flume-1to1.yaml [key=value ...]   (full-run keys, as --set)
#include <cstdio>
#include <string>
#include <vector>

#include "DemSection.hpp"
#include "armorflow/common/Error.hpp"
#include "armorflow/dem/DemModel.hpp"

using namespace armorflow;

int main(int argc, char** argv) {
  if (argc < 2) {
    std::fprintf(stderr, "usage: %s CONFIG [key=value ...]\n", argv[0]);
    return 2;
  }
  try {
    const std::vector<std::string> overrides(argv + 2, argv + argc);
    const dem::DemSettings settings = bench::loadDemSection(argv[1], overrides).settings;
    const dem::DemModel model(settings);  // builds the scene (the log line has the figures)
    std::printf("bodies %zu, balls %zu, critical time step %.4g s\n", model.bodies().size(),
                model.balls().size(), model.criticalTimeStep());
  } catch (const Error& e) {
    std::fprintf(stderr, "error: %s\n", e.what());
    return static_cast<int>(e.code());
  }
  return 0;
}
