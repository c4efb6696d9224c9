#pragma once
// The registry of drag laws: one checked-in table (DragLawRegistry.cpp) of name, coefficient
// function and one-line description. The config key "drag.law" takes these names.
#include <span>
#include <string>
#include <string_view>
#include <vector>

namespace armorflow::fluid {

// β_p (kg/s) such that F_drag = β_p (u − v); arguments porosity (-), diameter (m), fluid density
// (kg/m³), viscosity (Pa·s), slip speed |u − v| (m/s).
using DragCoefficientFn = double (*)(double porosity, double diameter, double fluidDensity,
                                     double viscosity, double slipSpeed);

struct DragLawEntry {
  std::string_view name;
  DragCoefficientFn coefficient;
  std::string_view description;
};

std::span<const DragLawEntry> dragLawRegistry();
std::vector<std::string> dragLawNames();
// The entry named `name`; an unknown name throws armorflow::Error(Config) listing valid names.
const DragLawEntry& findDragLaw(std::string_view name);

}  // namespace armorflow::fluid
