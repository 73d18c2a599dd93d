#pragma once

#include <chrono>
#include <cstdint>
#include <functional>
#include <ostream>
#include <string>

namespace base
{
  /// Reports the progress of a long loop: on a terminal one bar redrawn in
  /// place, otherwise a plain line every `line_interval` seconds (log files,
  /// CI), nothing at all when quiet.
  ///
  /// The rate and the ETA come from the average over the whole elapsed time,
  /// not from the last update, whose rate fluctuates with the flow and the
  /// neighbour-list rebuilds.
  class ProgressReporter
  {
  public:
    enum class Style
    {
      terminal_bar,
      plain_lines,
      quiet
    };

    /// Seconds since an arbitrary start; replaced in tests.
    using Clock = std::function<double()>;

    ProgressReporter(std::string label, std::int64_t total, std::string unit, std::ostream &out,
                     Style style, double line_interval = 30.0, Clock clock = steady_seconds);

    /// The style for stderr: a bar when it is a terminal, plain lines if not.
    static Style style_for_stderr(bool quiet);

    /// Restarts the clock with @p done units already finished (a phase that
    /// begins now, or a resumed run): the rate counts only what follows.
    void restart(std::int64_t done);

    /// Records that @p done of the total units are finished and reports if it is time.
    void update(std::int64_t done);

    /// Reports the final state once.
    void finish();

    /// "1h 02m", "3m 12s", "45s".
    static std::string format_duration(double seconds);

  private:
    static double steady_seconds();
    void report(std::int64_t done, double elapsed);

    std::string label;
    std::int64_t total;
    std::string unit;
    std::ostream &out;
    Style style;
    double line_interval;
    Clock clock;
    double start;
    double last_report = -1e300;
    std::int64_t last_done = 0;
    std::int64_t first_done = 0; ///< done at the start of the clock
  };
} // namespace base
