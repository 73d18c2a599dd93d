#pragma once

#include <limits>
#include <string>

namespace base
{
  /// An interval of allowed values. The parameter files check the closed
  /// interval through their patterns; validate() checks open ends too.
  struct Range
  {
    double lower;
    double upper = std::numeric_limits<double>::max();
    bool lower_open = false;
    bool upper_open = false;

    bool contains(double value) const;
    /// "(0, 0.6]", "[1, inf)".
    std::string to_string() const;
  };

  /// Throws InputError "KEY = VALUE is outside the allowed range RANGE" unless
  /// @p range holds @p value.
  void require_in_range(const std::string &key, double value, const Range &range);

  /// @p value as a message writes it: shortest default form, "inf" for the
  /// largest double (an unbounded range's end).
  std::string format_number(double value);
} // namespace base
