#pragma once

#include <ostream>
#include <string>
#include <vector>

namespace coupling
{
  /// The whole of run_case behind its command line: parse the options, read
  /// and check the case, write the run's parameters.prm and summary.json, and
  /// run the stages of the chosen mode. Returns the exit status (exit_status.h);
  /// errors in the input are reported on @p err, never thrown.
  int run_case(const std::vector<std::string> &arguments, std::ostream &out, std::ostream &err);
} // namespace coupling
