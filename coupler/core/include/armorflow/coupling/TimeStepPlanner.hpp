#pragma once
// Choosing the coupling interval (plain functions, no transport).
//
// The DEM's stable step comes from its stiffnesses and masses, the CFD's from CFL and viscous
// limits. The coupling interval is an integer multiple n of the DEM step, no longer than the CFD's
// stable step, and short against the particle relaxation time tau_p (the acceleration-number
// rule used by CFDEMcoupling: interval / tau_p <= 0.005 by default, see
// ../shared/reference/README.md). tau_p = 4 rho_s d / (3 rho_f C_d |u|) with the
// Schiller-Naumann C_d at the largest inlet velocity of the schedule (Clift et al. 1978).
#include <string>

namespace armorflow::coupling {

struct TimeStepRules {
  double requestedInterval = 0.0;  // s; 0 = choose automatically
  double maxRelaxationRatio = 0.005;
  bool enforceRelaxationRule = true;  // false: only warn
  double maxInterval = 1.0;           // s, hard cap
};

struct TimeStepChoice {
  double demTimeStep = 0;   // s
  double cfdTimeStep = 0;   // s (= interval)
  double interval = 0;      // s
  long substeps = 1;        // DEM steps per coupling step
  double relaxationTime = 0;  // s, tau_p of the smallest/lightest particle
  double ratio = 0;           // interval / tau_p
  std::string explanation;    // logged by the coupler
};

// Particle relaxation time (s) of a sphere of diameter d (m), density rhoS (kg/m^3) moving at
// speed u (m/s) relative to a fluid of density rhoF (kg/m^3) and viscosity mu (Pa s).
double particleRelaxationTime(double d, double rhoS, double rhoF, double mu, double u);

// Throws armorflow::Error(Config) when the rule is violated and enforced.
TimeStepChoice chooseTimeSteps(double demStable, double cfdStable, double relaxationTime,
                               const TimeStepRules& rules);

}  // namespace armorflow::coupling
