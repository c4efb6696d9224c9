// Time-step planning (acceleration-number rule) and the pre-flow criterion.
#include <gtest/gtest.h>

#include <cmath>

#include "armorflow/common/Error.hpp"
#include "armorflow/coupling/PreflowMonitor.hpp"
#include "armorflow/coupling/TimeStepPlanner.hpp"

using namespace armorflow;
using namespace armorflow::coupling;

TEST(RelaxationTime, StokesLimitAndNewtonRegime) {
  // Low Re: tau_p = rho_s d^2 / (18 mu) / (1 + 0.15 Re^0.687) (Schiller-Naumann), here Re = 1e-5.
  const double d = 1e-5, rhoS = 2500, mu = 1e-3, re = 1000 * 1e-6 * d / mu;
  const double expected = rhoS * d * d / (18 * mu) / (1 + 0.15 * std::pow(re, 0.687));
  EXPECT_NEAR(particleRelaxationTime(d, rhoS, 1000, mu, 1e-6), expected, 1e-12 * expected);
  // Newton regime (Re > 1000, C_d = 0.44): tau_p = 4 rho_s d / (3 rho_f 0.44 u), exact.
  const double t = particleRelaxationTime(0.109, 2650, 1000, 1e-3, 1.7);
  EXPECT_NEAR(t, 4 * 2650 * 0.109 / (3 * 1000 * 0.44 * 1.7), 1e-12);
}

TEST(TimeStepPlanner, IntervalIsAnIntegerMultipleWithinAllLimits) {
  TimeStepRules rules;  // ratio 0.005
  const double tau = 0.5;  // limit 2.5e-3 s
  const auto c = chooseTimeSteps(1e-5, 1e-2, tau, rules);
  EXPECT_EQ(c.substeps, 250);
  EXPECT_DOUBLE_EQ(c.interval, 250 * 1e-5);
  EXPECT_LE(c.ratio, 0.005 + 1e-12);
  // The CFD limit binds when it is shorter.
  const auto d = chooseTimeSteps(1e-5, 1e-3, tau, rules);
  EXPECT_EQ(d.substeps, 100);
  EXPECT_LE(d.interval, 1e-3);
  EXPECT_NE(d.explanation.find("100 DEM steps"), std::string::npos) << d.explanation;
}

TEST(TimeStepPlanner, ExplicitIntervalIsCheckedAgainstCfdStepAndRule) {
  TimeStepRules rules;
  rules.requestedInterval = 2e-3;
  const auto c = chooseTimeSteps(3e-5, 1e-2, 1.0, rules);
  EXPECT_EQ(c.substeps, 67);  // ceil(2e-3 / 3e-5)
  EXPECT_NEAR(c.demTimeStep * 67, 2e-3, 1e-15);
  EXPECT_LE(c.demTimeStep, 3e-5);
  rules.requestedInterval = 5e-2;  // longer than the CFD step
  EXPECT_THROW(chooseTimeSteps(3e-5, 1e-2, 1.0, rules), Error);
  rules.requestedInterval = 8e-3;  // 0.008 tau_p > 0.005
  try {
    chooseTimeSteps(3e-5, 1e-2, 1.0, rules);
    FAIL();
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), ExitCode::Config);
    EXPECT_NE(std::string(e.what()).find("coupling.max_relaxation_ratio"), std::string::npos);
  }
  rules.enforceRelaxationRule = false;  // only a warning then
  EXPECT_NO_THROW(chooseTimeSteps(3e-5, 1e-2, 1.0, rules));
  EXPECT_THROW(chooseTimeSteps(0.0, 1e-2, 1.0, TimeStepRules{}), Error);
}

TEST(PreflowMonitor, DevelopedWhenResidualAndProbeChangesAreSmall) {
  PreflowSettings s;
  s.window = 0.5;
  s.maxTime = 100;
  s.residualTolerance = 1e-4;
  s.probeChangeTolerance = 1e-3;
  PreflowMonitor m(s, 0.0);
  // u(t) = 1 - exp(-t/tau): the change u(t) - u(t - 0.5) = exp(-(t - 0.5)/tau)(1 - exp(-0.5/tau))
  // (relative to u ~ 1) falls below 1e-3 once t > 0.5 + tau ln((1 - e^{-0.5/tau}) / 1e-3).
  const double tau = 0.4, dt = 0.01;
  const double expected = 0.5 + tau * std::log((1 - std::exp(-0.5 / tau)) / 1e-3);
  double developedAt = -1;
  for (int i = 1; i < 10000 && developedAt < 0; ++i) {
    const double t = i * dt;
    if (m.update(t, 1e-6, {Vec3(1 - std::exp(-t / tau), 0, 0)})) developedAt = t;
  }
  EXPECT_NEAR(developedAt, expected, 2 * dt) << m.reason();
  EXPECT_NE(m.reason().find("developed after"), std::string::npos);
}

TEST(PreflowMonitor, StopsAtTheTimeLimitWhenNotDeveloped) {
  PreflowSettings s;
  s.maxTime = 1.0;
  s.window = 0.2;
  PreflowMonitor m(s, 5.0);
  bool done = false;
  int steps = 0;
  for (int i = 1; !done && i < 1000; ++i, ++steps)
    done = m.update(5.0 + 0.1 * i, 1.0 /* residual never converges */, {Vec3(std::sin(i), 0, 0)});
  EXPECT_EQ(steps, 10);
  EXPECT_NE(m.reason().find("time limit"), std::string::npos);
}
