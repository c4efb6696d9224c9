#include "armorflow/coupling/TimeStepPlanner.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "armorflow/common/Error.hpp"
#include "armorflow/common/Log.hpp"
#include "armorflow/fluid/DragLaws.hpp"

namespace armorflow::coupling {

double particleRelaxationTime(double d, double rhoS, double rhoF, double mu, double u) {
  if (!(d > 0) || !(rhoS > 0) || !(rhoF > 0) || !(mu > 0))
    throw Error(ExitCode::Config, "particle relaxation time needs positive d, densities, viscosity");
  const double speed = std::max(u, 1e-6);
  const double re = rhoF * speed * d / mu;
  const double cd = fluid::schillerNaumannCd(re);
  return 4.0 * rhoS * d / (3.0 * rhoF * cd * speed);
}

TimeStepChoice chooseTimeSteps(double demStable, double cfdStable, double relaxationTime,
                               const TimeStepRules& rules) {
  if (!(demStable > 0) || !std::isfinite(demStable))
    throw Error(ExitCode::Peer, fmt() << "DEM stable time step " << demStable << " s is not positive");
  if (!(cfdStable > 0) || !std::isfinite(cfdStable))
    throw Error(ExitCode::Peer, fmt() << "CFD stable time step " << cfdStable << " s is not positive");
  TimeStepChoice c;
  c.relaxationTime = relaxationTime;
  const double ruleLimit = relaxationTime > 0 ? rules.maxRelaxationRatio * relaxationTime
                                              : std::numeric_limits<double>::infinity();
  if (rules.requestedInterval > 0) {
    c.interval = rules.requestedInterval;
    if (c.interval > cfdStable * (1 + 1e-12))
      throw configError(fmt() << "key 'coupling.interval' = " << c.interval
                              << ": longer than the CFD's stable time step " << cfdStable
                              << " s; expected at most that (or 0 for automatic)");
    c.substeps = std::max(1L, static_cast<long>(std::ceil(c.interval / demStable - 1e-9)));
    c.demTimeStep = c.interval / static_cast<double>(c.substeps);
  } else {
    const double target = std::min({cfdStable, ruleLimit, rules.maxInterval});
    c.substeps = std::max(1L, static_cast<long>(std::floor(target / demStable * (1 + 1e-12))));
    c.demTimeStep = demStable;
    c.interval = static_cast<double>(c.substeps) * demStable;
  }
  c.cfdTimeStep = c.interval;
  c.ratio = relaxationTime > 0 ? c.interval / relaxationTime : 0.0;
  c.explanation = fmt() << "coupling interval " << c.interval << " s = " << c.substeps
                        << " DEM steps of " << c.demTimeStep << " s (DEM stable " << demStable
                        << " s, CFD stable " << cfdStable << " s); particle relaxation time "
                        << relaxationTime << " s, interval/tau_p = " << c.ratio << " (rule <= "
                        << rules.maxRelaxationRatio << ")";
  if (c.ratio > rules.maxRelaxationRatio * (1 + 1e-9)) {
    const std::string msg = fmt() << "coupling interval " << c.interval << " s is "
                                  << c.ratio << " particle relaxation times (tau_p = "
                                  << relaxationTime << " s); the acceleration-number rule asks for "
                                  << "at most " << rules.maxRelaxationRatio
                                  << " (key 'coupling.max_relaxation_ratio')";
    if (rules.enforceRelaxationRule && rules.requestedInterval > 0) throw configError(msg);
    Logger("coupler").warning(msg);
  }
  return c;
}

}  // namespace armorflow::coupling
