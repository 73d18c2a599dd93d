#pragma once

#include <base/enum_names.h>

#include <cmath>
#include <optional>
#include <string>
#include <vector>

namespace coupling
{
  /// Which stages of the pipeline a run executes.
  enum class Mode
  {
    full,     ///< DEM, coarse-graining, fit, continuum, comparison
    dem,      ///< the particle simulation and its observables only
    fit,      ///< everything after the DEM, from stored DEM output (--from)
    continuum ///< the continuum model alone, from the case (or from --from's fields)
  };
  inline constexpr base::EnumNames<Mode, 4> mode_names{{{Mode::full, "full"},
                                                        {Mode::dem, "dem"},
                                                        {Mode::fit, "fit"},
                                                        {Mode::continuum, "continuum"}}};

  /// The options of run_case, as given on the command line.
  struct CommandLine
  {
    std::string case_directory;
    Mode mode = Mode::full;
    std::string preset;
    std::vector<std::string> overrides; ///< "Section/Name=value", applied in order
    std::string from_directory;
    std::string output_directory;
    std::optional<int> threads;
    double max_wall_time = INFINITY; ///< [s]: then a checkpoint, and exit status 4
    bool resume = false;
    bool overwrite = false; ///< a new run may replace the run in its output folder
    bool validate_only = false;
    bool quiet = false;
    bool help = false;
    bool print_parameters = false;
  };

  /// Parses argv. Throws base::InputError for an unknown option, a missing
  /// value, an unknown mode, or options that contradict each other.
  CommandLine parse_command_line(const std::vector<std::string> &arguments);

  /// The text of --help.
  std::string usage();
} // namespace coupling
