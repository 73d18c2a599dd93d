#pragma once

namespace coupling
{
  /// Exit statuses of run_case, the same for every mode (README.md).
  enum ExitStatus : int
  {
    success = 0,
    failure = 1,        ///< an error that is not the input's: a file system or library failure
    bad_input = 2,      ///< unknown parameter, value out of range, refused set-up
    blow_up = 3,        ///< instability detected during the run; last good checkpoint kept
    wall_time_limit = 4 ///< stopped at --max-wall-time, or by SIGTERM or SIGINT, with a
                        ///< checkpoint; go on with --resume
  };
} // namespace coupling
