#include "armorflow/coupling/LoadRamp.hpp"

#include <cmath>

namespace armorflow::coupling {

double halfCosineRamp(double t, double duration) {
  if (!(duration > 0)) return t >= 0 ? 1.0 : 0.0;
  if (t <= 0) return 0.0;
  if (t >= duration) return 1.0;
  return 0.5 * (1.0 - std::cos(M_PI * t / duration));
}

}  // namespace armorflow::coupling
