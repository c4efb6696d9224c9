#include "armorflow/dem/ContactModelRegistry.hpp"

#include <array>

#include "armorflow/common/Error.hpp"
#include "armorflow/dem/LinearContactModel.hpp"

namespace armorflow::dem {
namespace {

std::unique_ptr<ContactModel> makeLinear(const ContactParams& s, const ContactParams& w, bool r) {
  return std::make_unique<LinearContactModel>(s, w, r, /*allowTension=*/true);
}
std::unique_ptr<ContactModel> makeLinearNoTension(const ContactParams& s, const ContactParams& w,
                                                  bool r) {
  return std::make_unique<LinearContactModel>(s, w, r, /*allowTension=*/false);
}

// The table. Add a model here (and nowhere else).
constexpr std::array kRegistry = {
    ContactModelEntry{"linear", &makeLinear,
                      "PFC linear model: kn, ks, Coulomb mu, dashpots beta_n/beta_s (full normal "
                      "dashpot); rrlinear rolling resistance if enabled"},
    ContactModelEntry{"linear_no_tension", &makeLinearNoTension,
                      "as linear, but the normal force is clamped at zero (no dashpot attraction; "
                      "PFC dashpot mode 1, LIGGGHTS limitForce)"},
};

}  // namespace

std::span<const ContactModelEntry> contactModelRegistry() { return kRegistry; }

std::vector<std::string> contactModelNames() {
  std::vector<std::string> names;
  for (const auto& e : kRegistry) names.emplace_back(e.name);
  return names;
}

std::unique_ptr<ContactModel> makeContactModel(std::string_view name, const ContactParams& stone,
                                               const ContactParams& wall, bool rollingResistance) {
  for (const auto& e : kRegistry)
    if (e.name == name) return e.factory(stone, wall, rollingResistance);
  std::string valid;
  for (const auto& e : kRegistry) valid += (valid.empty() ? "" : ", ") + std::string(e.name);
  throw configError("dem.contact.model = '" + std::string(name) +
                    "': unknown contact model; valid models: " + valid);
}

}  // namespace armorflow::dem
