// The DEM stage's lagged snapshots: after every snapshot, its J lagged ones
// at multiples of the lag, also where the next snapshot comes before the
// last lag of the previous (the kinematic fit of A reads them).

#include <dem/hdf5_file.h>

#include <tests/support/run_case_process.h>

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <iostream>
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
      dem::Hdf5Reader snapshot(entry.path());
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
          dem::Hdf5Reader file(lagged);
          EXPECT_EQ(file.read_attribute<std::int64_t>("/", "step"), step + j * lag_steps) << lagged;
          EXPECT_EQ(file.read<std::int64_t>("contacts/first").values.size(), 0u) << lagged;
          complete += j == 3;
        }
    }
  std::cout << "[ measured ] " << complete << " snapshots with all three lags\n";
  EXPECT_GE(complete, 3);
  fs::remove_all(work);
}
