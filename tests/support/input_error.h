#pragma once

#include <base/input_error.h>

#include <string>

namespace testing_support
{
  /// The message of the base::InputError that @p action throws, or "" if none.
  template <typename Action>
  std::string input_error_of(Action action)
  {
    try
      {
        action();
      }
    catch (const base::InputError &error)
      {
        return error.what();
      }
    return "";
  }
} // namespace testing_support
