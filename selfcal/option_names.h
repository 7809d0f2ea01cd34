// Enumerated options by name: the command line parses a name once into its enumerator
// (apps/enum_option.h), calibration.json gets the name back (NameOf); the library compares
// enumerators, never strings. Each option's table lives beside its enum.
#pragma once

#include <string>
#include <utility>
#include <vector>

namespace stereocal::selfcal {

// The names of an enum's values, in the order the help lists them.
template <class E>
using OptionNames = std::vector<std::pair<std::string, E>>;

// The name of `value` in `names` ("" when it has none).
template <class E>
std::string NameOf(const OptionNames<E>& names, E value) {
  for (const auto& [name, v] : names)
    if (v == value) return name;
  return "";
}

}  // namespace stereocal::selfcal
