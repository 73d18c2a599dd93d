// run_case --mode fit --from a small DEM output of this project kept in the
// repository (tests/data/dem_alpha5_n1000_seed1/README.md): the kinematic
// fits of S and A give the values recorded when it was made, within the
// spread of the same fit over outputs of six random seeds (docs/fit.md); a
// run --from a folder never writes into it.

#include <tests/support/run_case_process.h>

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <iostream>
#include <string>
#include <vector>

namespace
{
  namespace fs = std::filesystem;

  const fs::path case_alpha5 = fs::path(SOURCE_DIR) / "cases" / "drum_alpha5";
  const fs::path stored_run = fs::path(SOURCE_DIR) / "tests" / "data" / "dem_alpha5_n1000_seed1";
} // namespace

// Recorded on 2026-12-15 (commit of this test), the ci preset, the kinematic
// fit: S = 5.794 um, A = 0.0784. (Since the fit adds back the diffusive
// velocity, 2026-12-22, S = 6.334 um, 0.2 standard deviations higher.) The same fit to the outputs
// of seeds 1 to 6 (README.md there) gave S = 8.23 +- 2.69 um and A = 0.0815 +- 0.0119 (mean,
// standard deviation): a change to the fit, the coarse-graining or the
// reading of snapshots that moves either by more than one seed-to-seed
// standard deviation is more than sampling would explain, and fails.
TEST(RunCaseStoredRun, FitsTheStoredDemOutputAsRecorded)
{
  const fs::path work = test_support::fresh_directory("drum_stored_run_cli");
  const auto result = test_support::run_case(
      "'" + case_alpha5.string() + "' --mode fit --preset ci --quiet --from '" +
          stored_run.string() + "' --output fit --set 'Continuum/Model coefficients=kinematic fit'",
      work);
  ASSERT_EQ(result.status, 0) << result.output;
  const auto summary = test_support::read_json(work / "fit" / "summary.json");
  const auto &kinematic = summary["fit"]["kinematic"];
  const double s = kinematic["segregation_length_m"].get<double>();
  const double a = kinematic["diffusion_coefficient"].get<double>();
  std::cout << "[ measured ] S = " << s << " m, A = " << a << '\n';
  EXPECT_NEAR(s, 5.794e-6, 2.69e-6);
  EXPECT_NEAR(a, 0.0784, 0.0119);
  // Six snapshots (N_r = 0 to 1.25 by quarters) with three lags each, and
  // the final particles.h5 without; those of the averaging window (its
  // second half, from N_r = 0.75: 0.75, 1, 1.25 and the final one) give the
  // intervals, and those with lags A.
  EXPECT_EQ(kinematic["snapshots"], 4);
  EXPECT_EQ(kinematic["diffusion_records"], 3);
  EXPECT_EQ(summary["continuum"]["coefficients_source"], "kinematic fit");
  EXPECT_EQ(summary["continuum"]["diffusion_coefficient"].get<double>(), a);
  // The S = 0 baseline runs with the same A, not the case's.
  EXPECT_EQ(summary["comparison"]["without_segregation_run"]["diffusion_coefficient"].get<double>(),
            a);
  fs::remove_all(work);
}

// The per-class closure on the same stored output: the continuum takes the
// kinematic fit's class profile and the S of its extreme classes, and the
// comparison runs with it.
// Inverse fit target = shares: the inverse fit matches zone D and the radial
// index of the coarse-grained snapshots, and says so; without --quiet it
// reports the progress of the coarse-graining in snapshots and of the
// inverse fit in continuum runs, as the DEM does in steps.
TEST(RunCaseStoredRun, FitsZoneDAndTheIndexWithTheSharesTarget)
{
  const fs::path work = test_support::fresh_directory("drum_stored_run_shares");
  const auto result = test_support::run_case(
      "'" + case_alpha5.string() + "' --mode fit --preset ci --from '" + stored_run.string() +
          "' --output fit --set 'Continuum/Inverse fit target=shares'",
      work);
  ASSERT_EQ(result.status, 0) << result.output;
  EXPECT_NE(result.output.find("Coarse-graining"), std::string::npos) << result.output;
  EXPECT_NE(result.output.find("Fit: inverse fit"), std::string::npos) << result.output;
  EXPECT_NE(result.output.find("continuum runs"), std::string::npos) << result.output;
  const auto summary = test_support::read_json(work / "fit" / "summary.json");
  const auto &inverse = summary["fit"]["inverse"];
  EXPECT_NE(inverse["misfit_definition"].get<std::string>().find("zone D"), std::string::npos);
  EXPECT_LE(inverse["misfit"].get<double>(), inverse["misfit_at_start"].get<double>());
  EXPECT_GT(inverse["segregation_length_m"].get<double>(), 0);
  EXPECT_GT(inverse["diffusion_coefficient"].get<double>(), 0);
  EXPECT_EQ(summary["continuum"]["segregation_length_m"], inverse["segregation_length_m"]);
  fs::remove_all(work);
}

TEST(RunCaseStoredRun, RunsThePerClassClosureOnTheFittedProfile)
{
  const fs::path work = test_support::fresh_directory("drum_stored_run_per_class");
  const auto result =
      test_support::run_case("'" + case_alpha5.string() +
                                 "' --mode fit --preset ci --quiet --from '" + stored_run.string() +
                                 "' --output fit --set 'Continuum/Model coefficients=kinematic fit'"
                                 " --set 'Continuum/Closure=per class'",
                             work);
  ASSERT_EQ(result.status, 0) << result.output;
  const auto summary = test_support::read_json(work / "fit" / "summary.json");
  const auto &kinematic = summary["fit"]["kinematic"];
  const auto profile = kinematic["class_segregation_lengths_m"].get<std::vector<double>>();
  ASSERT_EQ(profile.size(), 5u);
  EXPECT_EQ(profile.front(), 0);
  EXPECT_EQ(kinematic["class_segregation_length_intervals_m"].size(), 5u);
  const double s = (profile.back() - profile.front()) / std::log(5.0);
  EXPECT_NEAR(kinematic["segregation_length_m"].get<double>(), s, 1e-12 * std::abs(s));
  // The polydisperse S is kept beside it, as recorded above.
  EXPECT_NEAR(kinematic["segregation_length_polydisperse_m"].get<double>(), 5.794e-6, 2.69e-6);
  const auto &continuum = summary["continuum"];
  EXPECT_EQ(continuum["closure"], "per class");
  EXPECT_EQ(continuum["class_profile"].get<std::vector<double>>(), profile);
  EXPECT_NEAR(continuum["segregation_length_m"].get<double>(), s, 1e-12 * std::abs(s));
  EXPECT_TRUE(std::isfinite(
      summary["comparison"]["continuum"]["radial_index_relative_l2_difference"].get<double>()));
  fs::remove_all(work);
}

// A run --from DIR only reads DIR: without --output it writes into a folder
// of its own, DIR/fit_run, and an --output that is DIR is refused before
// anything is written. The DEM run's files, its summary.json first, stay
// as they were, byte for byte.
TEST(RunCaseFit, ARunFromAFolderWritesIntoAFolderOfItsOwnNeverOverTheDemRun)
{
  const fs::path work = test_support::fresh_directory("drum_fit_own_folder");
  const fs::path dem = work / "dem";
  fs::copy(stored_run, dem, fs::copy_options::recursive);
  using test_support::contents_of;
  const auto before = contents_of(dem, dem / "fit_run");
  const std::string fit = "'" + case_alpha5.string() +
                          "' --mode fit --preset ci --quiet --from dem"
                          " --set 'Continuum/Model coefficients=kinematic fit'";

  for (const std::string &output :
       {std::string("dem"), std::string("./dem/"), "'" + dem.string() + "'"})
    {
      const auto refused = test_support::run_case(fit + " --output " + output, work);
      EXPECT_EQ(refused.status, 2) << refused.output;
      EXPECT_NE(refused.output.find("is the folder of --from"), std::string::npos)
          << refused.output;
      EXPECT_NE(refused.output.find("fit_run"), std::string::npos) << refused.output;
    }
  const auto continuum = test_support::run_case(
      "'" + case_alpha5.string() + "' --mode continuum --preset ci --quiet --from dem --output dem",
      work);
  EXPECT_EQ(continuum.status, 2) << continuum.output;
  EXPECT_NE(continuum.output.find("continuum_run"), std::string::npos) << continuum.output;
  EXPECT_EQ(contents_of(dem, dem / "fit_run"), before);

  const auto result = test_support::run_case(fit, work);
  ASSERT_EQ(result.status, 0) << result.output;
  const auto summary = test_support::read_json(dem / "fit_run" / "summary.json");
  EXPECT_EQ(summary["mode"], "fit");
  EXPECT_TRUE(fs::exists(dem / "fit_run" / "parameters.prm"));
  EXPECT_EQ(summary["dem_run"]["directory"], fs::absolute(dem).string());
  EXPECT_EQ(contents_of(dem, dem / "fit_run"), before);
  EXPECT_EQ(test_support::read_json(dem / "summary.json")["mode"], "dem");
  fs::remove_all(work);
}
