#include "armorflow/dem/TimeStep.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace armorflow::dem {

double criticalTimeStep(const BodyArrays& bodies, const BallArrays& balls,
                        const ContactParams& stone, const ContactParams& wall) {
  const double kn = std::max(stone.kn, wall.kn);
  const double ks = std::max(stone.ks, wall.ks);
  double dt = std::numeric_limits<double>::infinity();
  for (std::size_t b = 0; b < bodies.size(); ++b) {
    const double m = bodies.mass[b];
    double d = 0.0;
    const std::uint32_t k0 = bodies.firstBall[b];
    for (std::uint32_t k = k0; k < k0 + bodies.ballCount[b]; ++k)
      d = std::max(d, balls.offset[k].norm() + balls.radius[k]);
    const double iMin = bodies.inertia[b].minCoeff();
    const double mt = 1.0 / (1.0 / m + d * d / iMin);
    if (kn > 0.0) dt = std::min(dt, std::sqrt(m / kn));
    if (ks > 0.0) dt = std::min(dt, std::sqrt(mt / ks));
  }
  return dt;
}

}  // namespace armorflow::dem
