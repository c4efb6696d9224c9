#pragma once
// The registry of contact models: one checked-in table (ContactModelRegistry.cpp) of name,
// factory and one-line description. Config key dem.contact.model selects an entry by name.
#include <memory>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "armorflow/dem/ContactModel.hpp"

namespace armorflow::dem {

using ContactModelFactory = std::unique_ptr<ContactModel> (*)(const ContactParams& stone,
                                                              const ContactParams& wall,
                                                              bool rollingResistance);

struct ContactModelEntry {
  std::string_view name;
  ContactModelFactory factory;
  std::string_view description;
};

std::span<const ContactModelEntry> contactModelRegistry();
std::vector<std::string> contactModelNames();

// Builds the named model; an unknown name throws armorflow::Error(ExitCode::Config) naming the
// key dem.contact.model, the value and the valid names.
std::unique_ptr<ContactModel> makeContactModel(std::string_view name, const ContactParams& stone,
                                               const ContactParams& wall, bool rollingResistance);

}  // namespace armorflow::dem
