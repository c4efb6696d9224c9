#pragma once
// Ergun (1952) packed-bed pressure gradient, "Fluid flow through packed columns", Chem. Eng.
// Prog. 48:89-94:  dP/L = 150 mu (1-eps)^2 U / (eps^3 d^2) + 1.75 rho (1-eps) U^2 / (eps^3 d),
// U the superficial velocity. Plain functions of plain values (SI units).
namespace armorflow::cfd {

// Pa s / m^2: dP/L = ergunCoefficient * U.
inline double ergunCoefficient(double eps, double d, double rho, double mu, double U) {
  const double e3 = eps * eps * eps;
  const double s = 1.0 - eps;
  return 150.0 * mu * s * s / (e3 * d * d) + 1.75 * rho * s * (U < 0 ? -U : U) / (e3 * d);
}

// Pa/m.
inline double ergunPressureGradient(double eps, double d, double rho, double mu, double U) {
  return ergunCoefficient(eps, d, rho, mu, U) * U;
}

}  // namespace armorflow::cfd
