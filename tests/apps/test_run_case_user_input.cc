// Bad input that the user can fix ends run_case with exit status 2 and a
// message that names the file (and the line, where it has lines) or a
// parameter that exists; a failure that is not the input's (a full disk)
// ends it with exit status 1 and its message, never with a crash.

#include <tests/support/run_case_process.h>
#include <tests/support/scratch_files.h>

#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include <sys/wait.h>

namespace
{
  namespace fs = std::filesystem;

  const fs::path case_alpha5 = fs::path(SOURCE_DIR) / "cases" / "drum_alpha5";
  const fs::path stored_run = fs::path(SOURCE_DIR) / "tests" / "data" / "dem_alpha5_n1000_seed1";

  using test_support::Result;
  using test_support::expect_refused;
  using test_support::run_case;

  fs::path fresh_directory(const std::string &name)
  {
    return test_support::fresh_directory("drum_user_input_" + name);
  }

  using testing_support::read_file;

  /// The number of the first line of drum_alpha5's case.prm that holds @p needle.
  int line_of(const std::string &needle)
  {
    return testing_support::line_holding(case_alpha5 / "case.prm", needle);
  }

  /// A copy of drum_alpha5 in @p work/case whose case.prm is @p text.
  fs::path case_with_text(const fs::path &work, const std::string &text)
  {
    const fs::path directory = work / "case";
    fs::copy(case_alpha5, directory, fs::copy_options::recursive);
    std::ofstream(directory / "case.prm", std::ios::trunc) << text;
    return directory;
  }

  /// A copy of the stored DEM run in @p work/run.
  fs::path copy_of_stored_run(const fs::path &work)
  {
    const fs::path copy = work / "run";
    fs::copy(stored_run, copy, fs::copy_options::recursive);
    return copy;
  }

  /// @p file cut to half its size, as a copy that stopped half-way leaves it.
  void truncate_to_half(const fs::path &file)
  {
    fs::resize_file(file, fs::file_size(file) / 2);
  }

  const std::string fit_from = " --mode fit --preset ci --quiet --from run --output out";
} // namespace

// deal.II keeps the last of two lines that set one parameter without a word.
TEST(RunCaseUserInput, AParameterSetTwiceIsRefusedNamingTheFileBothLinesAndTheKey)
{
  const fs::path work = fresh_directory("twice");
  const std::string original = read_file(case_alpha5 / "case.prm");
  const int first = line_of("Number of particles");
  const int n_lines = static_cast<int>(std::count(original.begin(), original.end(), '\n'));
  const fs::path directory =
      case_with_text(work, original + "subsection Sample\n  set Number of particles = 700\nend\n");
  expect_refused(run_case("'" + directory.string() + "' --validate", work),
                 {(directory / "case.prm").string(), "Line <" + std::to_string(first) + ">",
                  "line <" + std::to_string(n_lines + 2) + ">", "Sample/Number of particles"});
  // A preset or --set that sets it again is what they are for.
  EXPECT_EQ(run_case("'" + case_alpha5.string() +
                         "' --validate --preset ci --set 'Sample/Number of particles=700'",
                     work)
                .status,
            0);
}

TEST(RunCaseUserInput, AnEmptyCaseFileIsRefused)
{
  const fs::path work = fresh_directory("empty_case");
  for (const std::string text : {"", "# only a comment\n\n"})
    {
      fs::remove_all(work / "case");
      const fs::path directory = case_with_text(work, text);
      expect_refused(run_case("'" + directory.string() + "' --validate", work),
                     {(directory / "case.prm").string(), "sets no parameter"});
    }
}

TEST(RunCaseUserInput, AnEmptyOptionValueIsRefused)
{
  const fs::path work = fresh_directory("empty_output");
  const std::string c = "'" + case_alpha5.string() + "' --mode dem --preset ci";
  expect_refused(run_case(c + " --output ''", work), {"--output", "empty"});
  expect_refused(run_case(c + " --preset ''", work), {"--preset", "empty"});
  EXPECT_TRUE(fs::is_empty(work));
}

// --validate says "valid" only for what the run then starts.
TEST(RunCaseUserInput, ValidateRefusesADrumTooSmallForItsParticlesAsTheRunDoes)
{
  const fs::path work = fresh_directory("small_drum");
  const std::string c =
      "'" + case_alpha5.string() + "' --mode dem --preset ci --set 'Drum/Diameter=2e-4'";
  const Result validated = run_case(c + " --validate", work);
  expect_refused(validated, {"cannot hold", "Drum/Diameter", "Sample/Filling degree"});
  EXPECT_EQ(validated.output.find("is valid"), std::string::npos) << validated.output;
  expect_refused(run_case(c + " --quiet --output out", work), {"cannot hold", "Drum/Diameter"});
  EXPECT_FALSE(fs::exists(work / "out"));
  // The other refusal of the DEM's set-up: a periodic slice shorter than
  // the reach of a pair of the largest particles.
  expect_refused(run_case("'" + case_alpha5.string() +
                              "' --mode dem --preset ci --set 'DEM/Axial boundary=periodic'"
                              " --set 'Drum/Length=8e-5' --validate",
                          work),
                 {"DEM/Axial boundary = periodic", "Drum/Length"});
}

TEST(RunCaseUserInput, TheBidisperseClosureWithFiveClassesIsRefusedNamingBothParameters)
{
  const fs::path work = fresh_directory("bidisperse");
  const std::string c =
      "'" + case_alpha5.string() + "' --validate --preset ci --set 'Continuum/Closure=bidisperse'";
  expect_refused(run_case(c, work),
                 {"Continuum/Closure = bidisperse", "Sample/Number of size classes = 5"});
  EXPECT_EQ(run_case(c + " --set 'Sample/Number of size classes=2'", work).status, 0);
}

// The warnings a run prints as it starts (a time step beyond the packed
// clusters' spring limits, allowed) are on the console of --validate too.
TEST(RunCaseUserInput, ValidatePrintsTheStabilityWarningsOfTheRun)
{
  const fs::path work = fresh_directory("validate_warnings");
  const Result result = run_case("'" + case_alpha5.string() +
                                     "' --validate --set 'DEM/Time step=1e-7'"
                                     " --set 'DEM/Allow time step beyond cluster limits=true'",
                                 work);
  EXPECT_EQ(result.status, 0) << result.output;
  EXPECT_NE(result.output.find("warning: "), std::string::npos) << result.output;
  EXPECT_NE(result.output.find("packed cluster"), std::string::npos) << result.output;
}

// A kinematic fit whose S comes out negative (here: the stored run with its
// size classes' diameters listed largest first, so that the small particles
// pass for the large ones) is a result the continuum cannot run with: said
// so, naming the parameter that lets the run go on.
TEST(RunCaseUserInput, ANegativeFittedSegregationLengthNamesTheParameterToChange)
{
  const fs::path work = fresh_directory("negative_s");
  const fs::path run = copy_of_stored_run(work);
  nlohmann::json summary = test_support::read_json(run / "summary.json");
  auto &diameters = summary["dem"]["size_classes"]["diameter_m"];
  std::reverse(diameters.begin(), diameters.end());
  std::ofstream(run / "summary.json", std::ios::trunc) << summary.dump(2);
  const Result result = run_case("'" + case_alpha5.string() + "'" + fit_from +
                                     " --set 'Continuum/Model coefficients=kinematic fit'",
                                 work);
  expect_refused(result, {"segregation length S = -", "Continuum/Model coefficients = case",
                          "Continuum/Segregation coefficient"});
  EXPECT_EQ(result.output.find("Continuum/Segregation length"), std::string::npos) << result.output;
}

// A later stage reads the files of an earlier run (--from): one cut short
// is the user's to replace, named, not a failure of the program.
TEST(RunCaseUserInput, ATruncatedParticleSnapshotIsRefusedNamingIt)
{
  const fs::path work = fresh_directory("truncated_snapshot");
  const fs::path run = copy_of_stored_run(work);
  truncate_to_half(run / "snapshots" / "rotation_0_2.h5");
  expect_refused(run_case("'" + case_alpha5.string() + "'" + fit_from, work),
                 {"run/snapshots/rotation_0_2.h5", "truncated"});
}

TEST(RunCaseUserInput, ATruncatedLaggedSnapshotIsRefusedNamingIt)
{
  const fs::path work = fresh_directory("truncated_lagged");
  const fs::path run = copy_of_stored_run(work);
  for (const auto &entry : fs::directory_iterator(run / "snapshots" / "lagged"))
    truncate_to_half(entry.path());
  const Result result = run_case("'" + case_alpha5.string() + "'" + fit_from, work);
  expect_refused(result, {"run/snapshots/lagged/rotation_", "_lag_1.h5", "truncated"});
}

TEST(RunCaseUserInput, ATruncatedCrossSectionIsRefusedNamingIt)
{
  const fs::path work = fresh_directory("truncated_cross_section");
  const fs::path run = copy_of_stored_run(work);
  fs::create_directories(run / "fields");
  fs::copy_file(run / "particles.h5", run / "fields" / "cross_section.h5");
  truncate_to_half(run / "fields" / "cross_section.h5");
  expect_refused(run_case("'" + case_alpha5.string() +
                              "' --mode continuum --preset ci --quiet --from run --output out",
                          work),
                 {"run/fields/cross_section.h5", "truncated"});
}

// A full disk while the DEM writes its checkpoint: exit status 1 with the
// message, not a crash in HDF5's clean-up at exit. The disk is a tmpfs of
// 160 KiB in a mount namespace of the test's own (unshare), big enough for
// the text files before the first checkpoint, too small for it.
TEST(RunCaseUserInput, AFullDiskEndsWithExitStatusOneAndTheMessage)
{
  const fs::path work = fresh_directory("full_disk");
  if (std::system("unshare --mount --map-root-user true > /dev/null 2>&1") != 0)
    GTEST_SKIP() << "no mount namespace here (unshare --mount --map-root-user)";
  fs::create_directories(work / "disk");
  const std::string command =
      "cd '" + work.string() +
      "' && unshare --mount --map-root-user sh -c \"mount -t tmpfs -o size=160k tmpfs disk && '" +
      RUN_CASE_EXECUTABLE + "' '" + case_alpha5.string() +
      "' --mode dem --preset ci --quiet --set 'Output/Checkpoint interval=0' --output disk/out\"";
  const Result result = test_support::run_shell(command);
  const std::string &output = result.output;
  ASSERT_NE(result.status, -1) << output;
  EXPECT_EQ(result.status, 1) << output;
  EXPECT_NE(output.find("run_case: failed: "), std::string::npos) << output;
  EXPECT_NE(output.find("checkpoint.h5"), std::string::npos) << output;
  EXPECT_NE(output.find("KiB free"), std::string::npos) << output;
}
