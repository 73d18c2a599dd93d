#include <base/progress_reporter.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <iomanip>
#include <sstream>

#include <unistd.h>

namespace base
{
  namespace
  {
    constexpr int bar_width = 30;
    constexpr double bar_redraw_interval = 0.2; // seconds: a redraw costs a write to the terminal
  }                                             // namespace

  ProgressReporter::ProgressReporter(std::string label, std::int64_t total, std::string unit,
                                     std::ostream &out, Style style, double line_interval,
                                     Clock clock)
      : label(std::move(label))
      , total(std::max<std::int64_t>(total, 1))
      , unit(std::move(unit))
      , out(out)
      , style(style)
      , line_interval(line_interval)
      , clock(std::move(clock))
      , start(this->clock())
  {
  }

  ProgressReporter::Style ProgressReporter::style_for_stderr(bool quiet)
  {
    if (quiet)
      return Style::quiet;
    return ::isatty(STDERR_FILENO) ? Style::terminal_bar : Style::plain_lines;
  }

  double ProgressReporter::steady_seconds()
  {
    return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch())
        .count();
  }

  void ProgressReporter::restart(std::int64_t done)
  {
    start = clock();
    first_done = last_done = done;
  }

  void ProgressReporter::update(std::int64_t done)
  {
    last_done = done;
    if (style == Style::quiet)
      return;
    const double now = clock();
    const double interval = style == Style::terminal_bar ? bar_redraw_interval : line_interval;
    if (now - last_report < interval)
      return;
    last_report = now;
    report(done, now - start);
  }

  void ProgressReporter::finish()
  {
    if (style == Style::quiet)
      return;
    report(last_done, clock() - start);
    if (style == Style::terminal_bar)
      out << '\n';
    out.flush();
  }

  std::string ProgressReporter::format_duration(double seconds)
  {
    if (!std::isfinite(seconds))
      return "?";
    const auto s = static_cast<std::int64_t>(std::llround(std::max(seconds, 0.0)));
    std::ostringstream text;
    text << std::setfill('0');
    if (s >= 3600)
      text << s / 3600 << "h " << std::setw(2) << (s % 3600) / 60 << "m";
    else if (s >= 60)
      text << s / 60 << "m " << std::setw(2) << s % 60 << "s";
    else
      text << s << "s";
    return text.str();
  }

  void ProgressReporter::report(std::int64_t done, double elapsed)
  {
    const double fraction = std::min(1.0, static_cast<double>(done) / total);
    const double rate = elapsed > 0 ? (done - first_done) / elapsed : 0.0;
    const double eta = rate > 0 ? (total - done) / rate : INFINITY;

    std::ostringstream line;
    line << label << ' ';
    if (style == Style::terminal_bar)
      {
        const int filled = static_cast<int>(fraction * bar_width);
        line << '[' << std::string(filled, '=') << std::string(bar_width - filled, ' ') << "] ";
      }
    line << std::fixed << std::setprecision(1) << 100 * fraction << "% " << std::scientific
         << std::setprecision(2) << rate << ' ' << unit << "/s, elapsed "
         << format_duration(elapsed) << ", ETA " << format_duration(eta);

    if (style == Style::terminal_bar)
      out << '\r' << line.str() << "\033[K" << std::flush;
    else
      out << line.str() << std::endl;
  }
} // namespace base
