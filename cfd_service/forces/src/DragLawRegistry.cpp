#include "armorflow/fluid/DragLawRegistry.hpp"

#include <array>

#include "armorflow/common/Error.hpp"
#include "armorflow/fluid/DragLaws.hpp"

namespace armorflow::fluid {
namespace {

// The table. Add a law here (and its test in tests/forces) to make it selectable.
constexpr std::array kDragLaws{
    DragLawEntry{"stokes", &stokesDragCoefficient,
                 "Stokes (1851), isolated sphere, creeping flow; ignores porosity"},
    DragLawEntry{"schiller_naumann", &schillerNaumannDragCoefficient,
                 "Schiller & Naumann (1933), isolated sphere, Cd = 0.44 above Re 1000"},
    DragLawEntry{"di_felice", &diFeliceDragCoefficient,
                 "Di Felice (1994), Dallavalle Cd with voidage function eps^(2-chi(Re_p))"},
    DragLawEntry{"ergun", &ergunDragCoefficient, "Ergun (1952) packed-bed law, any porosity"},
    DragLawEntry{"wen_yu", &wenYuDragCoefficient,
                 "Wen & Yu (1966), Schiller-Naumann Cd with eps^-2.65 (dilute)"},
    DragLawEntry{"gidaspow", &gidaspowDragCoefficient,
                 "Gidaspow (1994): Ergun below porosity 0.8, Wen-Yu above (discontinuous)"},
    DragLawEntry{"huilin_gidaspow", &huilinGidaspowDragCoefficient,
                 "Huilin & Gidaspow (2003): smooth arctan blend of Ergun and Wen-Yu at 0.8"},
};

}  // namespace

std::span<const DragLawEntry> dragLawRegistry() { return kDragLaws; }

std::vector<std::string> dragLawNames() {
  std::vector<std::string> names;
  for (const auto& e : kDragLaws) names.emplace_back(e.name);
  return names;
}

const DragLawEntry& findDragLaw(std::string_view name) {
  for (const auto& e : kDragLaws)
    if (e.name == name) return e;
  std::string valid;
  for (const auto& e : kDragLaws) valid += (valid.empty() ? "" : ", ") + std::string(e.name);
  throw configError("unknown drag law '" + std::string(name) + "'; valid: " + valid);
}

}  // namespace armorflow::fluid
