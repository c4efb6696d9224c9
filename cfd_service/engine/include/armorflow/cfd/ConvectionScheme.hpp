#pragma once
// Convection schemes for the momentum equations, applied as deferred correction on top of
// implicit first-order upwind (Khosla & Rubin 1974): the matrix stays an M-matrix and the
// converged solution has the order of the high-order face value.
// A scheme is a face-value function of the far-upwind, upwind and downwind values.
//   upwind         phi_U                                   first order
//   linear-upwind  3/2 phi_U - 1/2 phi_UU                  second order (Warming & Beam 1976)
//   quick          3/4 phi_U + 3/8 phi_D - 1/8 phi_UU       third order on uniform grids (Leonard
//   1979) central        (phi_U + phi_D)/2                       second order, unbounded van-leer
//   TVD, van Leer (1974) limiter            second order, bounded
#include <string>
#include <vector>

namespace armorflow::cfd {

using FaceValueFn = double (*)(double phiUU, double phiU, double phiD);

struct ConvectionScheme {
  const char* name;
  FaceValueFn faceValue;  // nullptr for pure upwind (no deferred correction)
  const char* description;
};

const std::vector<ConvectionScheme>& convectionSchemeRegistry();
// Throws armorflow::Error(ExitCode::Config) listing valid names for an unknown name.
const ConvectionScheme& findConvectionScheme(const std::string& name);
std::vector<std::string> convectionSchemeNames();

}  // namespace armorflow::cfd
