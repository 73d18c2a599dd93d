#pragma once

#include <base/input_error.h>

#include <array>
#include <string>
#include <string_view>
#include <utility>

namespace base
{
  /// The one table of names of an enum: used for the parameter pattern
  /// ("explicit|implicit"), for parsing and for printing, so a name is
  /// written once.
  template <typename Enum, std::size_t n>
  using EnumNames = std::array<std::pair<Enum, std::string_view>, n>;

  template <typename Enum, std::size_t n>
  std::string selection_pattern(const EnumNames<Enum, n> &names)
  {
    std::string pattern;
    for (const auto &[value, name] : names)
      pattern += (pattern.empty() ? "" : "|") + std::string(name);
    return pattern;
  }

  template <typename Enum, std::size_t n>
  Enum parse_enum(const EnumNames<Enum, n> &names, std::string_view text, std::string_view key)
  {
    for (const auto &[value, name] : names)
      if (name == text)
        return value;
    throw InputError(std::string(key) + " = " + std::string(text) + " is not one of " +
                     selection_pattern(names));
  }

  template <typename Enum, std::size_t n>
  std::string to_string(const EnumNames<Enum, n> &names, Enum value)
  {
    for (const auto &[candidate, name] : names)
      if (candidate == value)
        return std::string(name);
    return "unknown";
  }
} // namespace base
