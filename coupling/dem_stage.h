#pragma once

#include <coupling/case_parameters.h>

#include <dem/drum_run.h>

#include <nlohmann/json.hpp>

#include <filesystem>
#include <string>

namespace coupling
{
  /// The DEM stage of run_case: the drum run of dem::run_drum, reported as the
  /// "dem" section of summary.json (docs/output_format.md). A blow-up
  /// is reported there under "blow_up", a stop at the wall-time limit as
  /// "stopped_at_wall_time", one asked for by a signal (control.stop_signal)
  /// as "stopped_by_signal" with its name; the caller turns them into exit
  /// statuses 3 and 4.
  nlohmann::json run_dem_stage(const CaseParameters &parameters,
                               const dem::DrumRunControl &control);

  /// The "observables" section of a DEM run's "dem" summary (this engine's
  /// or one imported from dumps): the last sample, the averages over the
  /// window, the flow regime, zone D's radius and the forces by diameter.
  nlohmann::json observables_summary(const dem::DrumObservables &observables);

  /// "SIGTERM", "SIGINT", or "signal N".
  std::string signal_name(int signal);
} // namespace coupling
