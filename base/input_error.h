#pragma once

#include <stdexcept>
#include <string>

namespace base
{
  /// Bad input: a parameter out of range, a malformed file, a refused set-up.
  /// `run_case` turns it into exit status 2. The message names the parameter,
  /// the bad value and what is allowed, and the file and line where known.
  class InputError : public std::runtime_error
  {
  public:
    explicit InputError(const std::string &message)
        : std::runtime_error(message)
    {
    }
  };
} // namespace base
