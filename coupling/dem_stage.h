#pragma once

#include <coupling/case_parameters.h>

#include <dem/progress_reporter.h>

#include <nlohmann/json.hpp>

#include <filesystem>

namespace coupling
{
  /// The DEM stage of run_case: the drum run of dem::run_drum, reported as the
  /// "dem" section of summary.json (DESIGN.md's output contract). A blow-up
  /// is reported there under "blow_up"; the caller turns it into exit status 3.
  nlohmann::json run_dem_stage(const CaseParameters &parameters,
                               const std::filesystem::path &output_directory,
                               dem::ProgressReporter::Style progress_style);
} // namespace coupling
