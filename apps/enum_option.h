// An enumerated option: its name is looked up once, at the command line (an unknown name exits 2
// listing the names, CLI::IsMember), and the library gets the enumerator; the help and the default
// show the names. As --method: CLI11's CheckedTransformer would also take the enumerators'
// numbers and name them in its messages.
#pragma once

#include <CLI/CLI.hpp>
#include <string>
#include <vector>

#include "selfcal/option_names.h"

namespace stereocal::apps {

template <class E>
CLI::Option* AddEnumOption(CLI::App* cmd, const std::string& name, E* value,
                           const selfcal::OptionNames<E>& names, const std::string& help) {
  std::vector<std::string> keys;
  for (const auto& entry : names) keys.push_back(entry.first);
  return cmd
      ->add_option_function<std::string>(
          name,
          [value, names](const std::string& given) {
            for (const auto& [key, enumerator] : names)
              if (key == given) *value = enumerator;
          },
          help)
      ->check(CLI::IsMember(keys))
      ->default_str(selfcal::NameOf(names, *value));
}

}  // namespace stereocal::apps
