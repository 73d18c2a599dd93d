#pragma once

#include <map>
#include <string>

namespace continuum
{
  /// Versions of the numerical libraries this build of the continuum solver
  /// uses (deal.II, PETSc, MPI), recorded in every summary.json so that a
  /// result can be traced to the software that made it.
  std::map<std::string, std::string> library_versions();
} // namespace continuum
