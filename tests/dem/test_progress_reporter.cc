#include <base/progress_reporter.h>

#include <gtest/gtest.h>

#include <sstream>

TEST(ProgressReporter, PlainLinesAtTheIntervalWithAverageRateAndEta)
{
  double now = 0;
  std::ostringstream out;
  base::ProgressReporter progress("DEM", 100, "steps", out,
                                  base::ProgressReporter::Style::plain_lines, 10.0,
                                  [&] { return now; });
  now = 10;
  progress.update(25); // 2.5 steps/s on average: 75 steps left take 30 s
  now = 12;
  progress.update(40); // within the interval: no line
  now = 20;
  progress.update(40); // 2 steps/s on average: 60 steps left take 30 s
  const std::string text = out.str();
  EXPECT_NE(text.find("DEM 25.0% 2.50e+00 steps/s, elapsed 10s, ETA 30s\n"), std::string::npos)
      << text;
  EXPECT_NE(text.find("DEM 40.0% 2.00e+00 steps/s, elapsed 20s, ETA 30s\n"), std::string::npos)
      << text;
  EXPECT_EQ(std::count(text.begin(), text.end(), '\n'), 2);
}

TEST(ProgressReporter, RestartCountsTheRateFromWhatFollows)
{
  // A phase that begins late, or a resumed run with 60 of 100 steps done: the
  // rate and the ETA come from the steps since the restart only.
  double now = 100;
  std::ostringstream out;
  base::ProgressReporter progress("DEM", 100, "steps", out,
                                  base::ProgressReporter::Style::plain_lines, 10.0,
                                  [&] { return now; });
  now = 150;
  progress.restart(60);
  now = 160;
  progress.update(80); // 20 steps in 10 s: 20 left take 10 s
  EXPECT_EQ(out.str(), "DEM 80.0% 2.00e+00 steps/s, elapsed 10s, ETA 10s\n");
}

TEST(ProgressReporter, TerminalBarRedrawsInPlaceAndQuietPrintsNothing)
{
  double now = 0;
  std::ostringstream bar;
  base::ProgressReporter progress("DEM", 10, "steps", bar,
                                  base::ProgressReporter::Style::terminal_bar, 10.0,
                                  [&] { return now; });
  now = 1;
  progress.update(5);
  now = 2;
  progress.finish();
  EXPECT_EQ(bar.str().front(), '\r');
  EXPECT_NE(bar.str().find("[===============               ] 50.0%"), std::string::npos);

  std::ostringstream silent;
  base::ProgressReporter quiet("DEM", 10, "steps", silent, base::ProgressReporter::Style::quiet);
  quiet.update(5);
  quiet.finish();
  EXPECT_TRUE(silent.str().empty());
}

TEST(ProgressReporter, DurationsReadAsHoursMinutesSeconds)
{
  EXPECT_EQ(base::ProgressReporter::format_duration(45.4), "45s");
  EXPECT_EQ(base::ProgressReporter::format_duration(192), "3m 12s");
  EXPECT_EQ(base::ProgressReporter::format_duration(3720), "1h 02m");
  EXPECT_EQ(base::ProgressReporter::format_duration(1.0 / 0.0), "?");
}
