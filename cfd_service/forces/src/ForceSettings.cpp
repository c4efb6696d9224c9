#include "armorflow/fluid/ForceSettings.hpp"

#include <cmath>

#include "armorflow/common/Error.hpp"
#include "armorflow/common/Log.hpp"
#include "armorflow/fluid/DragLawRegistry.hpp"

namespace armorflow::fluid {
namespace {
void require(bool ok, const char* field, double value, const char* expected) {
  if (!ok)
    throw configError(fmt() << "force settings: '" << field << "' = " << value << ": expected "
                            << expected);
}
}  // namespace

std::string_view toString(Admittance a) {
  switch (a) {
    case Admittance::None:
      return "none";
    case Admittance::Vickery:
      return "vickery";
  }
  return "?";
}

Admittance admittanceFromString(std::string_view name) {
  if (name == "none") return Admittance::None;
  if (name == "vickery") return Admittance::Vickery;
  throw configError(fmt() << "force settings: 'turbulent_dispersion.admittance' = '" << name
                          << "': expected one of none, vickery");
}

void validateForceSettings(const ForceSettings& s) {
  findDragLaw(s.dragLaw);  // throws with the list of valid names
  require(std::isfinite(s.dragCorrectionFactor) && s.dragCorrectionFactor >= 0.0,
          "drag.correction_factor", s.dragCorrectionFactor, "a finite number >= 0");
  require(s.minPorosity > 0.0 && s.minPorosity <= 1.0, "min_porosity", s.minPorosity,
          "a number in (0, 1]");
  require(std::isfinite(s.lift.coefficient) && s.lift.coefficient >= 0.0, "lift.coefficient",
          s.lift.coefficient, "a finite number >= 0");
  require(std::isfinite(s.bedLift.coefficient) && s.bedLift.coefficient >= 0.0,
          "bed_lift.coefficient", s.bedLift.coefficient, "a finite number >= 0");
  require(std::isfinite(s.addedMass.coefficient) && s.addedMass.coefficient >= 0.0,
          "added_mass.coefficient", s.addedMass.coefficient, "a finite number >= 0");
  require(s.history.window > 0.0 && std::isfinite(s.history.window), "history.window",
          s.history.window, "a finite time > 0 s");
  require(s.history.maxSamples >= 2, "history.max_samples",
          static_cast<double>(s.history.maxSamples), "an integer >= 2");
  require(s.wallCorrection.minGap > 0.0 && std::isfinite(s.wallCorrection.minGap),
          "wall_correction.min_gap", s.wallCorrection.minGap, "a finite number > 0");
  for (const auto& w : s.wallCorrection.walls) {
    require(w.point.allFinite(), "wall_correction.walls[].point", w.point.norm(),
            "3 finite numbers");
    require(w.normal.allFinite() && w.normal.norm() > 0.0, "wall_correction.walls[].normal",
            w.normal.norm(), "a finite non-zero vector");
  }
  require(s.turbulentDispersion.correlationTime > 0.0 &&
              std::isfinite(s.turbulentDispersion.correlationTime),
          "turbulent_dispersion.correlation_time", s.turbulentDispersion.correlationTime,
          "a finite time > 0 s");
  const auto a = s.turbulentDispersion.admittance;
  if (a != Admittance::None && a != Admittance::Vickery)
    throw configError(fmt() << "force settings: 'turbulent_dispersion.admittance' = "
                            << static_cast<int>(a) << ": expected one of none, vickery");
}

bool usesTurbulentAdmittance(const ForceSettings& s) {
  return s.turbulentDispersion.enabled && s.turbulentDispersion.admittance == Admittance::Vickery;
}

}  // namespace armorflow::fluid
