// The DEM stage's lagged snapshots: after every snapshot, its J lagged ones
// at multiples of the lag, also where the next snapshot comes before the
// last lag of the previous (the kinematic fit of A reads them), and after a
// stop and --resume as without the stop.

#include <base/hdf5_file.h>

#include <tests/support/run_case_process.h>

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <set>
#include <sstream>
#include <string>

namespace
{
  namespace fs = std::filesystem;

  const fs::path case_alpha5 = fs::path(SOURCE_DIR) / "cases" / "drum_alpha5";
} // namespace

// 300 particles for 0.2 rotations with a snapshot at every output (about
// 0.03 rotations apart) and three lags of 0.02 rotations: the queues of
// consecutive snapshots interleave. Every snapshot whose last lag falls
// within the run has all three, each at its own multiple of the lag to the
// step, without contacts; none is written past the end.
TEST(RunCaseDem, LaggedSnapshotsFollowEverySnapshotAtTheirLags)
{
  const fs::path work = test_support::fresh_directory("drum_lagged_snapshots");
  const auto result = test_support::run_case(
      "'" + case_alpha5.string() +
          "' --mode dem --preset ci --quiet --output run --set 'Sample/Number of particles=300' "
          "--set 'Drum/Rotations=0.2' --set 'Output/Interval=0.002' "
          "--set 'Output/Snapshots per rotation=100' --set 'Output/Displacement lags=3' "
          "--set 'Output/Displacement lag=0.02'",
      work);
  ASSERT_EQ(result.status, 0) << result.output;
  const auto summary = test_support::read_json(work / "run" / "summary.json");
  const double period = summary["dem"]["drum"]["period_s"].get<double>();
  const double dt = summary["parameters"]["DEM"]["Time step"].get<double>();
  const auto lag_steps = static_cast<std::int64_t>(std::llround(0.02 * period / dt));

  int complete = 0;
  for (const auto &entry : fs::directory_iterator(work / "run" / "snapshots"))
    {
      if (entry.path().extension() != ".h5")
        continue;
      base::Hdf5Reader snapshot(entry.path());
      const auto step = snapshot.read_attribute<std::int64_t>("/", "step");
      const double rotations = snapshot.read_attribute<double>("/", "rotations");
      for (int j = 1; j <= 3; ++j)
        {
          const fs::path lagged =
              work / "run" / "snapshots" / "lagged" /
              (entry.path().stem().string() + "_lag_" + std::to_string(j) + ".h5");
          // Due after the run's last step, or before it (a step is 1e-5
          // rotations: nearer the end than that, either).
          const double due = rotations + j * lag_steps * dt / period;
          if (std::abs(due - 0.2) < 1e-5)
            continue;
          if (due > 0.2)
            {
              EXPECT_FALSE(fs::exists(lagged)) << lagged;
              continue;
            }
          ASSERT_TRUE(fs::exists(lagged)) << lagged;
          base::Hdf5Reader file(lagged);
          EXPECT_EQ(file.read_attribute<std::int64_t>("/", "step"), step + j * lag_steps) << lagged;
          EXPECT_EQ(file.read<std::int64_t>("contacts/first").values.size(), 0u) << lagged;
          complete += j == 3;
        }
    }
  std::cout << "[ measured ] " << complete << " snapshots with all three lags\n";
  EXPECT_GE(complete, 3);
  fs::remove_all(work);
}

namespace
{
  std::string read_bytes(const fs::path &path)
  {
    std::ifstream in(path, std::ios::binary);
    std::stringstream bytes;
    bytes << in.rdbuf();
    return bytes.str();
  }

  /// The names of the files in @p folder (empty if there is none).
  std::set<std::string> files_in(const fs::path &folder)
  {
    std::set<std::string> names;
    if (fs::is_directory(folder))
      for (const auto &entry : fs::directory_iterator(folder))
        names.insert(entry.path().filename().string());
    return names;
  }
} // namespace

// A run stopped while lagged snapshots are still due (a snapshot at every
// output, each followed by three lags of 0.02 rotations, more than an output
// interval apart: every stop while the drum turns leaves some due) writes
// them after --resume: the resumed run's lagged snapshots are those of the
// uninterrupted run, byte for byte.
TEST(RunCaseRestart, LaggedSnapshotsDueAtTheStopAreWrittenAfterTheResume)
{
  const fs::path work = test_support::fresh_directory("drum_restart_lagged");
  const std::string run =
      "'" + case_alpha5.string() +
      "' --mode dem --preset ci --quiet --threads 1"
      " --set 'Sample/Number of particles=300' --set 'Drum/Rotations=0.2'"
      " --set 'Output/Interval=0.002' --set 'Output/Checkpoint interval=0'"
      " --set 'Output/Snapshots per rotation=100'"
      " --set 'Output/Displacement lags=3' --set 'Output/Displacement lag=0.02'";
  const auto whole = test_support::run_case(run + " --output whole", work);
  ASSERT_EQ(whole.status, 0) << whole.output;
  const double run_seconds =
      test_support::read_json(work / "whole" / "summary.json")["dem"]["wall_seconds"].get<double>();

  // A stop while the drum turns, with lagged snapshots due: the wall-time
  // limit at a share of the whole run's time, later if it fell in the
  // settling, earlier if the run ended first.
  double share = 0.6;
  std::size_t due = 0;
  fs::path parts;
  for (int attempt = 0; attempt < 5 && due == 0; ++attempt)
    {
      parts = work / ("parts_" + std::to_string(attempt));
      const auto stopped =
          test_support::run_case(run + " --output '" + parts.string() + "' --max-wall-time " +
                                     std::to_string(std::max(0.05, share * run_seconds)),
                                 work);
      if (stopped.status == 0)
        {
          share *= 0.7;
          continue;
        }
      ASSERT_EQ(stopped.status, 4) << stopped.output;
      due = base::Hdf5Reader(parts / "checkpoint.h5")
                .read<std::int64_t>("run/pending_lags")
                .values.size() /
            3;
      share = std::min(0.95, share * 1.3);
    }
  ASSERT_GT(due, 0u) << "no stop with lagged snapshots due";
  std::cout << "[ measured ] " << due << " lagged snapshots due at the stop\n";

  const auto resumed =
      test_support::run_case(run + " --output '" + parts.string() + "' --resume", work);
  ASSERT_EQ(resumed.status, 0) << resumed.output;
  const fs::path lagged = fs::path("snapshots") / "lagged";
  const std::set<std::string> expected = files_in(work / "whole" / lagged);
  ASSERT_FALSE(expected.empty());
  EXPECT_EQ(files_in(parts / lagged), expected);
  for (const std::string &name : expected)
    EXPECT_EQ(read_bytes(parts / lagged / name), read_bytes(work / "whole" / lagged / name))
        << name;
  fs::remove_all(work);
}
