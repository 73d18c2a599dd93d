// Drives the real run_case executable: every bad input of a case or of its
// command line must be refused with exit status 2 and a message that names
// what is wrong, and a good run must leave parameters.prm and summary.json
// that repeat it.

#include <tests/support/run_case_process.h>
#include <tests/support/scratch_files.h>

#include <base/hdf5_file.h>

#include <nlohmann/json.hpp>

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <map>
#include <regex>
#include <sstream>
#include <vector>

namespace
{
  namespace fs = std::filesystem;

  const fs::path case_alpha5 = fs::path(SOURCE_DIR) / "cases" / "drum_alpha5";

  using test_support::expect_refused;
  using test_support::Result;
  using test_support::run_case;

  fs::path fresh_directory(const std::string &name)
  {
    return test_support::fresh_directory("drum_cli_" + name);
  }

  using testing_support::read_file;

  /// A copy of drum_alpha5 whose case.prm has line @p line_number replaced by @p text.
  fs::path case_with_line(const std::string &name, int line_number, const std::string &text)
  {
    const fs::path directory = fresh_directory(name) / "case";
    fs::copy(case_alpha5, directory, fs::copy_options::recursive);
    std::istringstream original(read_file(case_alpha5 / "case.prm"));
    std::ostringstream edited;
    std::string line;
    for (int number = 1; std::getline(original, line); ++number)
      edited << (number == line_number ? text : line) << '\n';
    std::ofstream(directory / "case.prm") << edited.str();
    return directory;
  }

  int line_of(const std::string &needle)
  {
    return testing_support::line_holding(case_alpha5 / "case.prm", needle);
  }

  /// Lines of a text, the header included.
  long count_lines(const std::string &text)
  {
    return std::count(text.begin(), text.end(), '\n');
  }

  /// The continuum alone on 64 cells of the analytic flowing layer from a
  /// uniform mixture, half a rotation, an output every quarter.
  const std::string flowing_layer_half_rotation = " --set 'Continuum/Kinematics=flowing layer'"
                                                  " --set 'Continuum/Initial mixture=uniform'"
                                                  " --set 'Continuum/Mesh refinements=2'"
                                                  " --set 'Continuum/Rotations=0.5'"
                                                  " --set 'Continuum/Output interval=0.25'";

} // namespace

TEST(RunCase, HelpListsModesAndOptions)
{
  const Result result = run_case("--help", fresh_directory("help"));
  EXPECT_EQ(result.status, 0);
  for (const std::string option :
       {"full", "dem", "fit", "--mode", "--preset", "--set", "--from", "--output", "--resume",
        "--overwrite", "--threads", "--validate", "--print-parameters", "--quiet", "exit status"})
    EXPECT_NE(result.output.find(option), std::string::npos) << option;
}

TEST(RunCase, ValidatePrintsResolvedParametersAndWritesNothing)
{
  const fs::path work = fresh_directory("validate");
  const Result result = run_case("'" + case_alpha5.string() +
                                     "' --preset quick --set 'DEM/Normal stiffness=0.5' --validate",
                                 work);
  EXPECT_EQ(result.status, 0) << result.output;
  EXPECT_TRUE(std::regex_search(result.output, std::regex("set Number of particles += 2000\n")));
  EXPECT_TRUE(std::regex_search(result.output, std::regex("set Normal stiffness += 0.5\n")));
  EXPECT_FALSE(fs::exists(work / "output"));
}

TEST(RunCase, UnknownParameterNamesFileLineAndName)
{
  const int line = line_of("Normal stiffness");
  const fs::path directory = case_with_line("unknown", line, "  set Normal stifness = 100");
  expect_refused(run_case("'" + directory.string() + "' --validate", directory),
                 {"Line <" + std::to_string(line) + ">", (directory / "case.prm").string(),
                  "Normal stifness"});
}

TEST(RunCase, MalformedLineNamesFileAndLine)
{
  const int line = line_of("Friction coefficient");
  const fs::path directory = case_with_line("malformed", line, "  Friction coefficient 0.5");
  expect_refused(run_case("'" + directory.string() + "' --validate", directory),
                 {"Line <" + std::to_string(line) + ">", "could not be parsed"});
}

TEST(RunCase, ValuesOutOfRangeNameParameterValueAndRange)
{
  const fs::path work = fresh_directory("range");
  const std::string c = "'" + case_alpha5.string() + "'";
  expect_refused(run_case(c + " --set 'DEM/Normal stiffness=-100'", work),
                 {"Normal stiffness", "-100", "0...MAX_DOUBLE"});
  expect_refused(run_case(c + " --set 'DEM/Tangential stiffness=0'", work),
                 {"DEM/Tangential stiffness = 0", "(0, inf)"});
  expect_refused(run_case(c + " --set 'Sample/Filling degree=0'", work),
                 {"Sample/Filling degree = 0", "(0, 0.6]"});
  expect_refused(run_case(c + " --set 'Sample/Filling degree=0.65'", work),
                 {"Filling degree", "0.65", "0...0.6"});
  expect_refused(run_case(c + " --set 'Sample/Size ratio=0.8'", work),
                 {"Size ratio", "0.8", "1...100"});
  expect_refused(run_case(c + " --set 'DEM/Wall model=stl'", work), {"stl", "mesh|analytic"});

  const int line = line_of("Filling degree");
  const fs::path directory = case_with_line("range_file", line, "  set Filling degree = 0.9");
  expect_refused(run_case("'" + directory.string() + "'", directory),
                 {"Line <" + std::to_string(line) + ">", "Filling degree", "0.9"});
  EXPECT_FALSE(fs::exists(work / "output"));
}

TEST(RunCase, MissingCaseUnknownPresetUnknownModeAndUnwritableOutput)
{
  const fs::path work = fresh_directory("refusals");
  const std::string c = "'" + case_alpha5.string() + "'";
  expect_refused(run_case("'" + (work / "no_such_case").string() + "'", work),
                 {"no_such_case", "does not exist"});
  expect_refused(run_case(c + " --preset fast", work), {"unknown preset fast", "ci, paper, quick"});
  expect_refused(run_case(c + " --mode particles", work), {"particles", "full|dem|fit"});
  expect_refused(run_case(c + " --frobnicate", work), {"unknown option --frobnicate"});

  std::ofstream(work / "a_file") << "not a folder";
  expect_refused(run_case(c + " --output '" + (work / "a_file" / "out").string() + "'", work),
                 {"cannot create output folder", "a_file"});
}

TEST(RunCaseFit, FoldersWithoutAFinishedDemRunAreRefused)
{
  const fs::path work = fresh_directory("fit_refusals");
  const std::string fit = "'" + case_alpha5.string() + "' --mode fit --quiet";
  fs::create_directories(work / "empty");
  expect_refused(run_case(fit + " --from empty --output a", work),
                 {"--from empty", "no summary.json"});
  fs::create_directories(work / "settings_only");
  std::ofstream(work / "settings_only" / "summary.json") << "{\"stages\": {}}";
  expect_refused(run_case(fit + " --from settings_only --output b", work),
                 {"no finished DEM stage"});
  expect_refused(run_case(fit + " --from no_such_folder --output c", work),
                 {"no_such_folder", "no such folder"});
  // (--mode fit needs --from; out-of-range values are refused before anything runs.)
  expect_refused(
      run_case("'" + case_alpha5.string() + "' --validate --set 'Coarse graining/Element degree=7'",
               work),
      {"Element degree", "7"});
  expect_refused(run_case("'" + case_alpha5.string() + "' --mode fit --output e", work),
                 {"--mode fit needs --from"});
}

// Without --quiet the continuum stage reports its progress in output
// intervals, with a rate and an estimate, as the DEM does in steps.
TEST(RunCaseContinuum, ReportsItsProgressInOutputIntervals)
{
  const fs::path work = fresh_directory("continuum_progress");
  const Result result =
      run_case("'" + case_alpha5.string() + "' --mode continuum --preset ci --output b" +
                   flowing_layer_half_rotation,
               work);
  ASSERT_EQ(result.status, 0) << result.output;
  EXPECT_NE(result.output.find("Continuum 100.0%"), std::string::npos) << result.output;
  EXPECT_NE(result.output.find("outputs/s"), std::string::npos) << result.output;
}

TEST(RunCaseContinuum, FlowingLayerRunsFromTheCaseAlone)
{
  const fs::path work = fresh_directory("continuum_alone");
  const std::string c = "'" + case_alpha5.string() + "' --mode continuum --preset ci --quiet";
  // The DEM's fields are needed unless the kinematics and the mixture are
  // analytic.
  expect_refused(run_case(c + " --output a", work), {"Continuum/Kinematics", "--from"});
  const Result result = run_case(c + " --output b" + flowing_layer_half_rotation, work);
  ASSERT_EQ(result.status, 0) << result.output;
  const auto summary = nlohmann::json::parse(read_file(work / "b" / "summary.json"));
  EXPECT_EQ(summary["stages"]["continuum"], "done");
  EXPECT_FALSE(summary.contains("dem"));
  const auto &continuum = summary["continuum"];
  EXPECT_EQ(continuum["cells"], 64);
  EXPECT_NEAR(continuum["bed"]["slope_angle_from_horizontal_deg"].get<double>(), 40, 1e-9);
  EXPECT_LT(continuum["largest_sum_defect"].get<double>(), 1e-10);
  EXPECT_GT(continuum["lowest_concentration"].get<double>(), -1e-3);
  EXPECT_TRUE(continuum["bounds"]["kept"].get<bool>());
  EXPECT_GT(continuum["largest_cell_peclet_number"].get<double>(), 0);
  // Zone D holds half of the particles at the start, by construction (to
  // the quadrature of its indicator: on 64 cells the share is a step
  // function of the radius); the mixture then segregates radially, the
  // large particles outwards.
  EXPECT_NEAR(continuum["first"]["zone_D_share"].get<double>(), 0.5, 5e-3);
  EXPECT_NEAR(continuum["first"]["radial_segregation_index"].get<double>(), 0, 1e-9);
  EXPECT_GT(continuum["last"]["radial_segregation_index"].get<double>(), 0.05);
  EXPECT_EQ(count_lines(read_file(work / "b" / "continuum" / "zone_shares.csv")), 4);
  EXPECT_TRUE(fs::exists(work / "b" / "continuum" / "concentrations_0002.pvtu"));

  // In 3-D over the drum's length, with the axial zones.
  const Result volume = run_case(c + " --output c --set 'Continuum/Kinematics=flowing layer'"
                                     " --set 'Continuum/Initial mixture=uniform'"
                                     " --set 'Continuum/Dimension=3'"
                                     " --set 'Continuum/Mesh refinements=1'"
                                     " --set 'Continuum/Rotations=0.1'",
                                 work);
  ASSERT_EQ(volume.status, 0) << volume.output;
  const auto in_3d = nlohmann::json::parse(read_file(work / "c" / "summary.json"))["continuum"];
  EXPECT_EQ(in_3d["dimension"], 3);
  EXPECT_LT(in_3d["largest_sum_defect"].get<double>(), 1e-10);
  double slabs = 0;
  for (const char *zone : {"zone_A_share", "zone_B_share", "zone_C_share"})
    slabs += in_3d["last"][zone].get<double>() * (zone[5] == 'A' ? 1 : 2);
  EXPECT_NEAR(slabs, 1.0, 1e-9) << "the five slabs hold every particle";

  // With nothing varying along the axis, the 3-D run on two layers of
  // cells, each much longer than wide, is the 2-D run: the stabilisation
  // takes the width of the cross-section's cells, not their length.
  const std::string half_disk = c + " --set 'Continuum/Kinematics=flowing layer'"
                                    " --set 'Continuum/Initial mixture=uniform'"
                                    " --set 'Continuum/Mesh refinements=2'"
                                    " --set 'Continuum/Rotations=0.1'";
  ASSERT_EQ(run_case(half_disk + " --output d", work).status, 0);
  ASSERT_EQ(run_case(half_disk + " --output e --set 'Continuum/Dimension=3'"
                                 " --set 'Continuum/Axial layers=2'",
                     work)
                .status,
            0);
  const auto in_2d = nlohmann::json::parse(read_file(work / "d" / "summary.json"))["continuum"];
  const auto layered = nlohmann::json::parse(read_file(work / "e" / "summary.json"))["continuum"];
  EXPECT_EQ(layered["cells"].get<int>(), 2 * in_2d["cells"].get<int>());
  for (const char *observable : {"zone_D_share", "radial_segregation_index"})
    EXPECT_NEAR(layered["last"][observable].get<double>(), in_2d["last"][observable].get<double>(),
                1e-9)
        << observable;
  EXPECT_GT(in_2d["last"]["radial_segregation_index"].get<double>(), 0.01)
      << "the mixture has segregated, so that the comparison can fail";
}

TEST(RunCaseContinuum, PlainGalerkinFarAboveCellPecletNumberOneFailsWithExitStatusThree)
{
  // A = 0.001 (a layer Peclet number of about 500): Galerkin's oscillations leave its
  // Newton systems beyond GMRES (bench/stability_map.py), which the run
  // reports as the method's failure, not as a crash.
  const fs::path work = fresh_directory("continuum_galerkin_failure");
  const Result result = run_case(
      "'" + case_alpha5.string() +
          "' --mode continuum --preset ci --quiet --output run"
          " --set 'Continuum/Kinematics=flowing layer' --set 'Continuum/Initial mixture=uniform'"
          " --set 'Continuum/Stabilisation=galerkin' --set 'Continuum/Discontinuity "
          "capturing=false'"
          " --set 'Continuum/Diffusion coefficient=0.001' --set 'Continuum/Rotations=0.1'",
      work);
  EXPECT_EQ(result.status, 3) << result.output;
  const auto continuum =
      nlohmann::json::parse(read_file(work / "run" / "summary.json"))["continuum"];
  EXPECT_NE(continuum["convergence_failure"].get<std::string>().find("GMRES"), std::string::npos);
  EXPECT_GT(continuum["largest_cell_peclet_number_in_the_layer"].get<double>(), 100);
}

TEST(RunCaseContinuum, TwoProcessesGiveTheAnswerOfOne)
{
  const fs::path work = fresh_directory("continuum_mpi");
  // Open MPI refuses root (CI's containers) without these; MPICH ignores them.
  const std::string mpirun = "OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1 "
                             "mpirun -np 2 --oversubscribe";
  const std::string c = "'" + case_alpha5.string() + "' --preset ci --quiet";
  expect_refused(run_case(c + " --mode dem --output a", work, mpirun),
                 {"mpirun (2 processes)", "--mode continuum only"});

  const std::string flowing_layer = c + " --mode continuum" + flowing_layer_half_rotation;
  const Result one = run_case(flowing_layer + " --output one", work);
  const Result two = run_case(flowing_layer + " --output two", work, mpirun);
  ASSERT_EQ(one.status, 0) << one.output;
  ASSERT_EQ(two.status, 0) << two.output;
  const auto serial = nlohmann::json::parse(read_file(work / "one" / "summary.json"));
  const auto parallel = nlohmann::json::parse(read_file(work / "two" / "summary.json"));
  EXPECT_EQ(parallel["processes"], 2);
  EXPECT_EQ(parallel["continuum"]["processes"], 2);
  // The same answer to the solvers' tolerances (Newton 1e-6 on nodal values;
  // block-Jacobi changes GMRES's path).
  for (const char *value : {"zone_D_share", "radial_segregation_index"})
    EXPECT_NEAR(parallel["continuum"]["last"][value].get<double>(),
                serial["continuum"]["last"][value].get<double>(), 1e-6)
        << value;
  // One writer: the table has its header and three rows, as in one process.
  EXPECT_EQ(read_file(work / "two" / "continuum" / "zone_shares.csv").size(),
            read_file(work / "one" / "continuum" / "zone_shares.csv").size());
  EXPECT_EQ(count_lines(read_file(work / "two" / "continuum" / "zone_shares.csv")), 4);
  EXPECT_TRUE(fs::exists(work / "two" / "continuum" / "concentrations_0002.pvtu"));
}

TEST(RunCase, RunWritesParametersThatRepeatItAndAnAtomicSummary)
{
  const fs::path work = fresh_directory("run");
  // A short run: this test is about the files, not the physics.
  const Result result = run_case("'" + case_alpha5.string() +
                                     "' --mode dem --preset ci --set 'Drum/Froude number=0.3' "
                                     "--set 'Drum/Maximum settling time=0.002' "
                                     "--set 'Drum/Rotations=0.01' --output run --threads 1 --quiet",
                                 work);
  ASSERT_EQ(result.status, 0) << result.output;

  const auto summary = nlohmann::json::parse(read_file(work / "run" / "summary.json"));
  EXPECT_EQ(summary["case"], "drum_alpha5");
  EXPECT_EQ(summary["mode"], "dem");
  EXPECT_EQ(summary["preset"], "ci");
  EXPECT_EQ(summary["threads"], 1);
  EXPECT_EQ(summary["parameters"]["Drum"]["Froude number"], 0.3);
  EXPECT_EQ(summary["parameters"]["Sample"]["Number of particles"], 1000);
  EXPECT_EQ(summary["parameters"]["DEM"]["Normal stiffness"], 1.0); // the ci preset's

  // parameters.prm alone repeats the run: as a case file it resolves to the same values.
  const fs::path repeat = work / "repeat";
  fs::create_directories(repeat);
  fs::copy_file(work / "run" / "parameters.prm", repeat / "case.prm");
  ASSERT_EQ(run_case("repeat --output again --quiet", work).status, 0);
  const auto again = nlohmann::json::parse(read_file(work / "again" / "summary.json"));
  EXPECT_EQ(again["parameters"], summary["parameters"]);

  // A refused run into the same folder leaves the earlier results untouched.
  const std::string before = read_file(work / "run" / "summary.json");
  EXPECT_EQ(
      run_case("'" + case_alpha5.string() + "' --output run --set 'DEM/Density=0'", work).status,
      2);
  EXPECT_EQ(read_file(work / "run" / "summary.json"), before);
  for (const auto &file : fs::directory_iterator(work / "run"))
    EXPECT_EQ(file.path().string().find(".tmp."), std::string::npos) << file.path();
}

// A new run never mixes its files with another run's: in a folder that holds
// one (its summary.json, parameters.prm, checkpoint.h5 or particles.h5) it is
// refused, naming the folder and --overwrite, and leaves that run as it was;
// with --overwrite the previous run's files go first, so that none of them
// (a stale snapshot, a full run's fields) is read as this run's. Files that
// are no run's stay.
TEST(RunCase, ANewRunInTheFolderOfAnotherIsRefusedUnlessOverwrite)
{
  const fs::path work = fresh_directory("occupied");
  const std::string c = "'" + case_alpha5.string() +
                        "' --mode dem --preset ci --quiet --threads 1"
                        " --set 'Sample/Number of particles=300'"
                        " --set 'Drum/Maximum settling time=0.002' --set 'Drum/Rotations=0.01'";
  fs::create_directories(work / "run");
  std::ofstream(work / "run" / "notes.txt") << "the user's own";
  ASSERT_EQ(run_case(c + " --output run", work).status, 0);

  std::map<std::string, std::string> before;
  for (const std::string file : {"summary.json", "parameters.prm", "dem_statistics.csv"})
    before[file] = read_file(work / "run" / file);
  const Result again = run_case(c + " --output run --set 'Sample/Random seed=2'", work);
  expect_refused(again, {"output folder run", "holds another run", "--overwrite"});
  for (const auto &[file, text] : before)
    EXPECT_EQ(read_file(work / "run" / file), text) << file;

  for (const std::string marker : {"summary.json", "parameters.prm", "particles.h5"})
    {
      const fs::path folder = work / ("only_" + marker);
      fs::create_directories(folder);
      std::ofstream(folder / marker) << "x";
      expect_refused(run_case(c + " --output '" + folder.string() + "'", work),
                     {folder.string(), marker, "--overwrite"});
      EXPECT_EQ(std::distance(fs::directory_iterator(folder), fs::directory_iterator()), 1)
          << marker;
    }
  expect_refused(run_case(c + " --output run --resume --overwrite", work),
                 {"--resume", "--overwrite"});
  // --overwrite never removes what the run reads.
  fs::create_directories(work / "run" / "fit");
  expect_refused(run_case("'" + case_alpha5.string() +
                              "' --mode continuum --quiet --from run/fit --output run --overwrite",
                          work),
                 {"--overwrite would remove", "the folder of --from"});
  EXPECT_EQ(read_file(work / "run" / "summary.json"), before["summary.json"]);
  fs::remove(work / "run" / "fit");

  // Stale files of the earlier run, and of a full run before it.
  fs::create_directories(work / "run" / "fields");
  std::ofstream(work / "run" / "fields" / "cross_section.h5") << "stale";
  std::ofstream(work / "run" / "snapshots" / "rotation_7.h5") << "stale";
  const Result replaced =
      run_case(c + " --output run --overwrite --set 'Sample/Random seed=2'", work);
  ASSERT_EQ(replaced.status, 0) << replaced.output;
  const auto summary = nlohmann::json::parse(read_file(work / "run" / "summary.json"));
  EXPECT_EQ(summary["parameters"]["Sample"]["Random seed"], 2);
  EXPECT_NE(read_file(work / "run" / "parameters.prm"), before["parameters.prm"]);
  EXPECT_FALSE(fs::exists(work / "run" / "fields"));
  EXPECT_FALSE(fs::exists(work / "run" / "snapshots" / "rotation_7.h5"));
  EXPECT_TRUE(fs::exists(work / "run" / "snapshots" / "rotation_0.h5"));
  EXPECT_EQ(read_file(work / "run" / "notes.txt"), "the user's own");
}

TEST(RunCaseDem, UnstableTimeStepsAreRefusedBeforeTheRun)
{
  const fs::path work = fresh_directory("dem_refusals");
  const std::string c = "'" + case_alpha5.string() + "' --mode dem";
  expect_refused(run_case(c + " --set 'DEM/Dashpot integration=explicit' --output a", work),
                 {"explicit normal dashpot", "3.66519e-08", "DEM/Dashpot integration = implicit",
                  "Allow unstable time step"});
  expect_refused(run_case(c + " --set 'DEM/Time step=2e-7' --output b", work),
                 {"normal spring of the smallest pair", "1.91447e-07", "2e-07"});
  expect_refused(run_case(c + " --set 'DEM/Time step=2e-7' --validate", work),
                 {"normal spring of the smallest pair"});
  // The seed's dt is beyond the packed clusters' spring limits: refused
  // unless the case accepts it.
  expect_refused(
      run_case(c + " --set 'DEM/Time step=1e-7' --validate", work),
      {"packed cluster of the smallest class", "Allow time step beyond cluster limits = true"});
  EXPECT_FALSE(fs::exists(work / "a" / "summary.json"));
}

TEST(RunCaseDem, BlowUpIsDetectedAndReportedWithExitStatusThree)
{
  // The seed's explicit dashpots at the seed's dt, allowed on purpose: the
  // smallest pairs' dashpots amplify instead of damping.
  const fs::path work = fresh_directory("dem_blow_up");
  const Result result = run_case(
      "'" + case_alpha5.string() +
          "' --mode dem --quiet --output run --set 'Sample/Number of particles=300' "
          "--set 'DEM/Time step=1e-7' --set 'DEM/Allow time step beyond cluster limits=true' "
          "--set 'DEM/Dashpot integration=explicit' --set 'DEM/Allow unstable time step=true' "
          "--set 'Output/Interval=0.0005'",
      work);
  EXPECT_EQ(result.status, 3) << result.output;
  EXPECT_NE(result.output.find("blow-up in the DEM stage"), std::string::npos);
  // The limits it runs beyond, on the console as in summary.json.
  EXPECT_NE(result.output.find("warning: DEM/Time step = 1e-07 s exceeds the explicit normal "
                               "dashpot of the smallest pair"),
            std::string::npos)
      << result.output;
  const auto summary = nlohmann::json::parse(read_file(work / "run" / "summary.json"));
  EXPECT_EQ(summary["stages"]["dem"], "blow-up");
  EXPECT_TRUE(summary["dem"]["blow_up"].is_string());
  EXPECT_LE(summary["dem"]["steps"].get<double>(), 0.0005 / 1e-7 + 1); // within one interval
}

TEST(RunCaseDem, AnUnstableTimeStepIsABlowUpBeforeAnyLoss)
{
  // The ci preset's law (k_n = 1 N/m) at 2.5e-6 s, 1.3 times the normal-spring
  // limit of the smallest pair, 2 sqrt(m*/k_n) = 1.9e-6 s, allowed on purpose
  // (bench/stability_map.py). The implicit stage integrates each contact's
  // spring-dashpot creep over the step, so the heavily damped smallest pairs
  // stay bounded beyond that limit; the instability grows in a few contacts,
  // whose overlaps, kept every step, the run checks with its kinetic energy:
  // it stops before any particle leaves the drum.
  const fs::path work = fresh_directory("dem_energy_blow_up");
  const Result result = run_case(
      "'" + case_alpha5.string() +
          "' --mode dem --preset ci --quiet --output run --set 'Sample/Number of particles=300' "
          "--set 'DEM/Time step=2.5e-6' --set 'DEM/Allow unstable time step=true' "
          "--set 'Output/Interval=0.0006'",
      work);
  EXPECT_EQ(result.status, 3) << result.output;
  const auto dem = nlohmann::json::parse(read_file(work / "run" / "summary.json"))["dem"];
  const std::string blow_up = dem["blow_up"].get<std::string>();
  EXPECT_TRUE(blow_up.find("overlap") != std::string::npos ||
              blow_up.find("kinetic energy") != std::string::npos)
      << blow_up;
  EXPECT_GT(dem["largest_overlap_over_d_min"].get<double>(), 0.1);
  EXPECT_EQ(dem["lost_particles"].get<int>(), 0);
}

TEST(RunCaseDem, APeriodicSliceTurnsWithoutLateralWallsAndKeepsEveryParticle)
{
  const fs::path work = fresh_directory("dem_periodic");
  const std::string c = "'" + case_alpha5.string() +
                        "' --mode dem --preset ci --quiet --set 'DEM/Axial boundary=periodic'"
                        " --set 'Sample/Number of particles=300'";
  // 300 particles: a drum of 0.26 mm, its length 0.6 of that above the
  // 0.106 mm a period needs at alpha = 5.
  const Result result = run_case(c + " --output run --set 'Drum/Rotations=0.1'"
                                     " --set 'Drum/Length to diameter ratio=0.6'",
                                 work);
  ASSERT_EQ(result.status, 0) << result.output;
  const auto dem = nlohmann::json::parse(read_file(work / "run" / "summary.json"))["dem"];
  EXPECT_EQ(dem["lost_particles"].get<int>(), 0);
  EXPECT_GT(dem["contacts"]["particle"].get<int>(), 0);
  for (const auto &warning : dem["warnings"])
    EXPECT_EQ(warning.get<std::string>().find("lateral walls"), std::string::npos) << warning;
  // The ci preset's law (k_n = 1 N/m, dt = 4e-7 s): the smallest pair's
  // contact, pi sqrt(m*/k_n), lasts 7.5 steps, on a wall sqrt(2) times that.
  const double pair_mass = 0.5 * 3500 * M_PI / 6 * 1e-15;
  EXPECT_NEAR(dem["steps_per_smallest_contact"]["pair"].get<double>(),
              M_PI * std::sqrt(pair_mass / 1.0) / 4e-7, 1e-9);
  EXPECT_NEAR(dem["steps_per_smallest_contact"]["wall"].get<double>(),
              M_PI * std::sqrt(2 * pair_mass / 1.0) / 4e-7, 1e-9);
  // A period in which a pair of the largest particles could meet twice.
  expect_refused(run_case(c + " --output short --set 'Drum/Length=8e-5'", work),
                 {"DEM/Axial boundary = periodic", "Drum/Length"});
}

TEST(RunCaseDem, TheBedCountsAsSettledNoSoonerThanItCanFallThroughTheDrum)
{
  // The filled bed starts at rest, below the settling energy: with outputs
  // far more often than its fall takes, the first of them must not end the
  // settling.
  const fs::path work = fresh_directory("dem_settling");
  const Result result = run_case("'" + case_alpha5.string() +
                                     "' --mode dem --preset ci --quiet --output run"
                                     " --set 'Sample/Number of particles=300'"
                                     " --set 'Drum/Rotations=0.01' --set 'Output/Interval=0.0002'"
                                     " --set 'Output/Displacement lags=0'",
                                 work);
  ASSERT_EQ(result.status, 0) << result.output;
  const auto dem = nlohmann::json::parse(read_file(work / "run" / "summary.json"))["dem"];
  const double diameter = dem["drum"]["diameter_m"].get<double>();
  EXPECT_TRUE(dem["settling"]["settled"].get<bool>());
  EXPECT_GE(dem["settling"]["time_s"].get<double>(), std::sqrt(2 * diameter / 9.81));
}

TEST(RunCaseDem, CiPresetRunsSettleAndRotationWithoutLoss)
{
  const fs::path work = fresh_directory("dem_ci");
  // A snapshot an earlier run left in the folder is not taken for this run's.
  fs::create_directories(work / "run" / "snapshots");
  std::ofstream(work / "run" / "snapshots" / "rotation_7.h5") << "an earlier run's";
  const Result result = run_case("'" + case_alpha5.string() +
                                     "' --mode dem --preset ci --quiet --output run"
                                     " --set 'Output/Snapshots per rotation=4'",
                                 work);
  ASSERT_EQ(result.status, 0) << result.output;
  const auto summary = nlohmann::json::parse(read_file(work / "run" / "summary.json"));
  const auto &dem = summary["dem"];
  EXPECT_EQ(summary["stages"]["dem"], "done");
  EXPECT_EQ(dem["particles"], 1000);
  EXPECT_EQ(dem["lost_particles"], 0);
  EXPECT_TRUE(dem["settling"]["settled"].get<bool>());
  EXPECT_NEAR(dem["rotations"].get<double>(), 1.0, 1e-4);
  // The preset's contact is 100x softer than the seed's. The deepest
  // contact the law allows here: a sphere of the largest class (50 um) that
  // fell the drum's diameter onto the wall, v = sqrt(2 g D), whose damped
  // spring (zeta = gamma / (2 sqrt(m k_n)) = 0.165) stops it within
  // v / omega exp(-zeta / sqrt(1 - zeta^2) atan(sqrt(1 - zeta^2) / zeta)),
  // about 10 % of d_min; the settling bed and the turning one measure 2.5 to
  // 3.3 % (their peak changes with the last digits of a run).
  const double drum_diameter = dem["drum"]["diameter_m"].get<double>();
  const double heaviest = 3500 * M_PI / 6 * std::pow(50e-6, 3);
  const double omega = std::sqrt(1.0 / heaviest);
  const double zeta = 5e-6 / (2 * std::sqrt(heaviest * 1.0));
  const double damped =
      std::exp(-zeta / std::sqrt(1 - zeta * zeta) * std::atan(std::sqrt(1 - zeta * zeta) / zeta));
  const double deepest = std::sqrt(2 * 9.81 * drum_diameter) / omega * damped;
  EXPECT_LT(dem["largest_overlap_over_d_min"].get<double>(), deepest / 10e-6);
  EXPECT_GT(dem["particle_steps_per_second"].get<double>(), 0.0);
  EXPECT_LT(dem["stability"]["normal_spring_pair"]["dt_fraction"].get<double>(), 1.0);
  const std::string csv = read_file(work / "run" / "dem_statistics.csv");
  EXPECT_EQ(csv.rfind("# step, time [s]", 0), 0u);
  EXPECT_GT(std::count(csv.begin(), csv.end(), '\n'), 8);

  // The sample against eq. 4: a header and one row per class, as in the summary.
  const std::string sample = read_file(work / "run" / "sample_distribution.csv");
  EXPECT_EQ(sample.rfind("diameter_m,count,number_fraction,", 0), 0u);
  EXPECT_EQ(std::count(sample.begin(), sample.end(), '\n'), 6);
  ASSERT_EQ(dem["sample_distribution"].size(), 5u);
  EXPECT_DOUBLE_EQ(dem["sample_distribution"][4]["cumulative_volume_fraction"].get<double>(), 1.0);

  // Every file of the seed's observables and every figure.
  for (const std::string file :
       {"observables.csv", "trajectories.csv", "forces_by_diameter.csv", "stress_yy_profile.csv",
        "stress_rr_profile.csv", "velocity_fields.h5", "particles.h5", "snapshots/rotation_0_0.h5",
        "snapshots/rotation_0_3.h5", "particles.xdmf"})
    EXPECT_GT(fs::file_size(work / "run" / file), 100u) << file;
  EXPECT_EQ(summary["plots"], "done");
  for (const std::string figure :
       {"sample_distribution", "bed_by_size", "slope", "active_passive", "zones", "zone_map",
        "mixing_indices", "trajectories", "velocity_xz", "velocity_yz", "forces", "forces_axial",
        "stress_profiles"})
    EXPECT_TRUE(fs::is_regular_file(work / "run" / "plots" / (figure + ".png"))) << figure;
  // One row per output of the rotation (0.0025 s of a 0.079 s period).
  const std::string series = read_file(work / "run" / "observables.csv");
  EXPECT_EQ(std::count(series.begin(), series.end(), '\n'), 1 + 32);
  // None of the compared observables stands still over the rotation: a
  // constant one is broken, even where its average falls near the reference.
  std::istringstream rows(series);
  std::string row;
  std::getline(rows, row);
  const std::map<int, double> least_swing{{3, 1.0}, {7, 0.05}, {12, 0.02}, {18, 0.05}};
  std::map<int, std::pair<double, double>> range;
  while (std::getline(rows, row))
    {
      std::istringstream fields(row);
      std::string value;
      for (int column = 0; std::getline(fields, value, ','); ++column)
        if (least_swing.count(column) && value.find("nan") == std::string::npos)
          {
            auto &[low, high] = range.try_emplace(column, INFINITY, -INFINITY).first->second;
            low = std::min(low, std::stod(value));
            high = std::max(high, std::stod(value));
          }
    }
  for (const auto &[column, swing] : least_swing)
    EXPECT_GT(range[column].second - range[column].first, swing) << "column " << column;

  // The window averages against the stored reference, within 3 standard
  // deviations over five random seeds (scripts/make_case_reference.py).
  const fs::path reference = case_alpha5 / "reference";
  std::istringstream tolerance_lines(read_file(reference / "ci_tolerances.txt"));
  std::string comment, tolerances_text;
  std::getline(tolerance_lines, comment);
  std::getline(tolerance_lines, tolerances_text);
  std::istringstream tolerances(tolerances_text);
  std::string reference_text = read_file(reference / "ci_observables.txt");
  std::ostringstream measured;
  measured << reference_text.substr(0, reference_text.find('\n') + 1) << std::setprecision(10);
  std::string options;
  const auto &average = dem["observables"]["average"];
  int field = 1;
  for (const std::string key : {"beta_from_vertical_deg", "active_share", "zone_D_share",
                                "radial_segregation_index", "lacey_index"})
    {
      double tolerance = 0;
      ASSERT_TRUE(tolerances >> tolerance) << key;
      ASSERT_TRUE(average[key].is_number()) << key << " is undefined";
      measured << (field > 1 ? " " : "") << average[key].get<double>();
      options += " -a " + std::to_string(tolerance) + ":" + std::to_string(field++);
    }
  measured << '\n';
  std::ofstream(work / "measured.txt") << measured.str();
  const std::string numdiff = "numdiff -q" + options + " '" +
                              (reference / "ci_observables.txt").string() + "' '" +
                              (work / "measured.txt").string() + "'";
  EXPECT_EQ(std::system(numdiff.c_str()), 0)
      << numdiff << "\nreference: " << reference_text << "measured: " << measured.str();

  // The stored snapshots coarse-grain in a later run from the folder
  // (--mode fit --from): each one on the cross-section and along y and r,
  // the mass kept to the Lucy kernel's quadrature error at w/4 (below 1e-5
  // with a thousand particles), the files that ParaView and the fit read.
  const Result fit = run_case("'" + case_alpha5.string() +
                                  "' --mode fit --preset ci --quiet --from run --output fit",
                              work);
  ASSERT_EQ(fit.status, 0) << fit.output;
  const auto fitted = nlohmann::json::parse(read_file(work / "fit" / "summary.json"));
  EXPECT_EQ(fitted["stages"]["coarse_graining"], "done");

  // The kinematic fit of S ran on the fields' segregation velocities, with
  // an interval from the snapshots, and the continuum took its S.
  EXPECT_EQ(fitted["stages"]["fit"], "done");
  const auto &kinematic = fitted["fit"]["kinematic"];
  const double s = kinematic["segregation_length_m"].get<double>();
  EXPECT_TRUE(std::isfinite(s));
  EXPECT_LT(kinematic["segregation_length_interval_m"][0].get<double>(), s);
  EXPECT_GT(kinematic["segregation_length_interval_m"][1].get<double>(), s);
  // The snapshots of the averaging window, the rotation's second half:
  // N_r = 0.5, 0.75 and the final particles.h5.
  EXPECT_EQ(kinematic["snapshots"], 3);
  EXPECT_GT(kinematic["points"].get<int>(), 100);
  EXPECT_GT(count_lines(read_file(work / "fit" / "fit" / "segregation_velocity.csv")), 100);
  EXPECT_EQ(fitted["fit"]["plots"], "done");
  EXPECT_GT(fs::file_size(work / "fit" / "plots" / "fit_segregation.png"), 100u);
  // The kinematic fit of A ran on the displacements over the three lags
  // after the two snapshots of the averaging window, N_r = 0.5 and 0.75 (the
  // final particles.h5 has none), with an interval from the two.
  const double a = kinematic["diffusion_coefficient"].get<double>();
  EXPECT_GT(a, 0);
  EXPECT_LT(kinematic["diffusion_coefficient_interval"][0].get<double>(), a);
  EXPECT_GT(kinematic["diffusion_coefficient_interval"][1].get<double>(), a);
  EXPECT_EQ(kinematic["diffusion_records"], 2);
  EXPECT_EQ(kinematic["diffusion_lags_s"].size(), 3u);
  EXPECT_GT(kinematic["diffusion_displacements"].get<int>(), 100);
  // Three lags per bin; a bin of tied gammadot dbar^2 may come out empty.
  const long displacement_rows =
      count_lines(read_file(work / "fit" / "fit" / "displacements.csv")) - 1;
  EXPECT_EQ(displacement_rows % 3, 0);
  EXPECT_GE(displacement_rows, 6 * 3);
  EXPECT_GT(fs::file_size(work / "fit" / "plots" / "fit_diffusion.png"), 100u);
  // The inverse fit started from the kinematic S and A, lowered
  // the misfit to the coarse-grained snapshots, and the continuum took its S
  // and A.
  const auto &inverse = fitted["fit"]["inverse"];
  EXPECT_EQ(inverse["start"]["segregation_length_m"].get<double>(), s);
  EXPECT_EQ(inverse["start"]["diffusion_coefficient"].get<double>(), a);
  EXPECT_EQ(kinematic["misfit"], inverse["misfit_at_start"]);
  EXPECT_EQ(inverse["snapshots"], 4);
  EXPECT_GT(inverse["continuum_solves"].get<int>(), 3);
  EXPECT_LE(inverse["misfit"].get<double>(), inverse["misfit_at_start"].get<double>());
  EXPECT_GT(inverse["segregation_length_m"].get<double>(), 0);
  EXPECT_GT(inverse["diffusion_coefficient"].get<double>(), 0);
  EXPECT_EQ(fitted["continuum"]["coefficients_source"], "inverse fit");
  EXPECT_EQ(fitted["continuum"]["segregation_length_m"], inverse["segregation_length_m"]);
  EXPECT_EQ(fitted["continuum"]["diffusion_coefficient"], inverse["diffusion_coefficient"]);

  // The comparison stage set the continuum's zone shares against the DEM's,
  // beside the continuum with S = 0; its numbers exist and are finite.
  EXPECT_EQ(fitted["stages"]["comparison"], "done");
  for (const char *run : {"continuum", "without_segregation"})
    for (const char *key :
         {"zone_D_gain_dem", "zone_D_gain_continuum", "zone_D_gain_relative_difference",
          "radial_index_final_dem", "radial_index_final_continuum",
          "radial_index_relative_l2_difference", "radial_index_time_to_90_percent_dem",
          "radial_index_time_to_90_percent_continuum", "zone_D_gain_windowed_dem",
          "zone_D_gain_windowed_continuum", "zone_D_gain_windowed_relative_difference",
          "radial_index_final_mean_dem", "radial_index_relative_l2_difference_to_final_mean"})
      EXPECT_TRUE(std::isfinite(fitted["comparison"][run][key].get<double>())) << run << " " << key;
  EXPECT_EQ(fitted["comparison"]["without_segregation_run"]["segregation_length_m"], 0.0);
  EXPECT_EQ(fitted["comparison"]["without_segregation_run"]["diffusion_coefficient"],
            fitted["fit"]["inverse"]["diffusion_coefficient"]);
  EXPECT_EQ(fitted["comparison"]["plots"], "done");
  EXPECT_GT(fs::file_size(work / "fit" / "plots" / "comparison_shares.png"), 100u);
  // The continuum's fields against the DEM's at the four snapshots after
  // the first, class by class; the maps side by side.
  const auto &against = fitted["continuum"]["fields_against_dem"];
  EXPECT_EQ(against["snapshots"], 4);
  // At the snapshots' own times: the continuum's step divides the DEM's
  // output interval, on whose multiples the snapshots lie (a step that did
  // not compared states up to a step, 0.02 rotations, later); but for the
  // last, the run's final particles at its end, off that grid: within a step.
  const auto offsets = against["time_offsets_rotations"].get<std::vector<double>>();
  ASSERT_EQ(offsets.size(), 4u);
  const double step = fitted["continuum"]["time_step_s"].get<double>() /
                      summary["dem"]["drum"]["period_s"].get<double>();
  for (std::size_t s = 0; s + 1 < offsets.size(); ++s)
    EXPECT_LT(std::abs(offsets[s]), 1e-9) << "snapshot " << s + 1;
  EXPECT_GE(offsets.back(), 0);
  EXPECT_LT(offsets.back(), step);
  for (const char *key : {"largest_rms_difference", "largest_max_difference"})
    {
      EXPECT_GT(against[key].get<double>(), 0) << key;
      EXPECT_LT(against[key].get<double>(), 1) << key;
    }
  EXPECT_EQ(against["last"]["rms_difference"].size(), 5u);
  EXPECT_EQ(count_lines(read_file(work / "fit" / "continuum" / "field_differences.csv")),
            1 + 4 * 5);
  EXPECT_GT(fs::file_size(work / "fit" / "plots" / "comparison_maps.png"), 100u);

  // The continuum stage ran on the fields: from the first snapshot's
  // concentrations, in the projected DEM flow, for the preset's rotation,
  // keeping sum c_k = 1 as solved.
  EXPECT_EQ(fitted["stages"]["continuum"], "done");
  const auto &continuum = fitted["continuum"];
  EXPECT_EQ(continuum["kinematics"], "dem fields");
  EXPECT_EQ(continuum["initial_mixture"], "fields/cross_section.h5, snapshot_0");
  // The run's end, within the step that reaches it.
  EXPECT_GE(continuum["rotations"].get<double>(), 1.0 - 1e-9);
  EXPECT_LT(continuum["rotations"].get<double>(), 1.0 + step);
  EXPECT_LT(continuum["largest_sum_defect"].get<double>(), 1e-10);
  EXPECT_GT(continuum["lowest_concentration"].get<double>(), -1e-3);
  for (const char *when : {"first", "last"})
    for (const char *key : {"zone_D_share", "radial_segregation_index"})
      EXPECT_TRUE(std::isfinite(continuum[when][key].get<double>())) << when << " " << key;
  EXPECT_TRUE(fs::exists(work / "fit" / "continuum" / "concentrations.pvd"));
  EXPECT_EQ(count_lines(read_file(work / "fit" / "continuum" / "zone_shares.csv")), 3);
  const auto &fields = fitted["coarse_graining"];
  // rotation_0_0.h5 to rotation_0_3.h5 and the final particles.h5; the
  // average over the second half of the rotation: N_r = 0.5, 0.75 and 1.
  EXPECT_EQ(fields["snapshots"].size(), 5u);
  EXPECT_FALSE(fs::exists(work / "run" / "snapshots" / "rotation_7.h5"));
  EXPECT_EQ(fields["averaged_snapshots"], 3);
  EXPECT_LT(fields["largest_mass_relative_error"].get<double>(), 1e-5);
  EXPECT_EQ(fields["plots"], "done");
  for (const std::string file :
       {"fields/cross_section.h5", "fields/cross_section.xdmf", "fields/cross_section_average.xdmf",
        "fields/cross_section_per_rotation.xdmf", "fields/profile_y.h5", "fields/profile_r.h5",
        "fields/profile_y_average.csv", "fields/profile_r_average.csv", "fields/bed_average.vtu",
        "fields/bed.pvd", "fields/bed_snapshot_0.vtu", "fields/bed_snapshot_4.vtu",
        "plots/fields_cross_section.png", "plots/fields_profiles.png"})
    EXPECT_GT(fs::file_size(work / "fit" / file), 100u) << file;

  // With the volume grid, the 3-D continuum starts from the DEM's mixture
  // over the drum's length, averaged over each node's layers: it varies
  // along the axis (the extruded cross-section's gives 0.2 in each of the
  // five slabs), it sums to 1, and the axial zones are compared.
  const Result volume = run_case("'" + case_alpha5.string() +
                                     "' --mode fit --preset ci --quiet --from run --output fit3"
                                     " --set 'Coarse graining/Volume grid=true'"
                                     " --set 'Coarse graining/Mesh refinements=2'"
                                     " --set 'Continuum/Model coefficients=case'"
                                     " --set 'Continuum/Dimension=3'"
                                     " --set 'Continuum/Axial layers=5'"
                                     " --set 'Continuum/Rotations=0.05'",
                                 work);
  ASSERT_EQ(volume.status, 0) << volume.output;
  const auto in_3d = nlohmann::json::parse(read_file(work / "fit3" / "summary.json"));
  EXPECT_EQ(in_3d["continuum"]["initial_mixture"],
            "fields/volume.h5, snapshot_0, averaged over the layers");
  EXPECT_LT(in_3d["continuum"]["largest_sum_defect"].get<double>(), 1e-10);
  const auto &start = in_3d["continuum"]["first"];
  EXPECT_NEAR(start["zone_A_share"].get<double>() + 2 * start["zone_B_share"].get<double>() +
                  2 * start["zone_C_share"].get<double>(),
              1.0, 1e-9);
  EXPECT_GT(std::abs(start["zone_C_share"].get<double>() - 0.2), 1e-4);
  EXPECT_TRUE(in_3d["comparison"]["continuum"]["axial_zones"].is_object())
      << in_3d["comparison"].dump();

  // The fit run records the DEM's drum, and a continuum run --from it takes
  // that drum, not the case's: with the case at 4,000 particles the drum
  // would be larger, its period longer, and so the time step in seconds.
  EXPECT_EQ(fitted["dem_run"]["drum"], dem["drum"]);
  const Result from_fit = run_case("'" + case_alpha5.string() +
                                       "' --mode continuum --preset ci --quiet --from fit"
                                       " --output from_fit"
                                       " --set 'Sample/Number of particles=4000'"
                                       " --set 'Continuum/Model coefficients=case'"
                                       " --set 'Continuum/Rotations=0.05'",
                                   work);
  ASSERT_EQ(from_fit.status, 0) << from_fit.output;
  const auto continued = nlohmann::json::parse(read_file(work / "from_fit" / "summary.json"));
  EXPECT_EQ(continued["dem_run"]["drum"], dem["drum"]);
  EXPECT_NEAR(continued["continuum"]["time_step_s"].get<double>(),
              continuum["time_step_s"].get<double>(),
              1e-12 * continuum["time_step_s"].get<double>());
  EXPECT_EQ(continued["continuum"]["bed"], continuum["bed"]);

  // The bed's mesh lies below the free surface and holds most of the solid
  // (the rest is the kernels' fringe above the surface and beyond the wall).
  const auto &bed = fields["bed_mesh"];
  EXPECT_EQ(bed["cells"], 4 * 256);
  EXPECT_GT(bed["solid_share_inside"].get<double>(), 0.7);
  EXPECT_LT(bed["solid_share_inside"].get<double>(), 1.0);
  EXPECT_GT(bed["slope_angle_from_horizontal_deg"].get<double>(), 0.0);
  EXPECT_LT(bed["slope_angle_from_horizontal_deg"].get<double>(), 70.0);
  // The projected volume flux and velocity conserve mass on the mesh, which
  // the L2 projections of the coarse-grained fields do not.
  for (const std::string field : {"volume_flux", "velocity_constant_nu"})
    {
      const auto &defect = bed["flux_projection"][field];
      EXPECT_LT(defect["after"]["divergence"].get<double>(), 1e-9) << field;
      EXPECT_LT(defect["after"]["boundary_flux"].get<double>(), 1e-9) << field;
      EXPECT_GT(defect["before"]["divergence"].get<double>(), 1e-3) << field;
    }
  // Where the profile holds particles, the concentrations sum to one (to the
  // rounding of five values written with 9 significant digits).
  std::istringstream profile(read_file(work / "fit" / "fields" / "profile_y_average.csv"));
  std::getline(profile, row);
  int held = 0;
  while (std::getline(profile, row))
    {
      std::vector<double> values;
      std::istringstream cells(row);
      for (std::string cell; std::getline(cells, cell, ',');)
        values.push_back(std::stod(cell));
      ASSERT_GE(values.size(), 7u);
      if (values[1] <= 0)
        continue;
      EXPECT_NEAR(values[2] + values[3] + values[4] + values[5] + values[6], 1.0, 5e-9) << row;
      ++held;
    }
  EXPECT_GT(held, 10);
}

namespace
{
  /// A short turning drum (300 particles, a tenth of a turn, the ci preset's
  /// contact) that writes a row of dem_statistics.csv every 2 ms.
  std::string short_drum(double rotations = 0.1)
  {
    return "'" + case_alpha5.string() +
           "' --mode dem --preset ci --quiet --set 'Sample/Number of particles=300' "
           "--set 'Drum/Rotations=" +
           std::to_string(rotations) + "' --set 'Output/Interval=0.002'";
  }
} // namespace

TEST(RunCaseRestart, StopAtTheWallTimeLimitThenResumeWritesWhatAnUninterruptedRunWrites)
{
  const fs::path work = fresh_directory("restart_wall_time");
  ASSERT_EQ(run_case(short_drum() + " --output whole", work).status, 0);

  const Result stopped = run_case(short_drum() + " --output parts --max-wall-time 1", work);
  ASSERT_EQ(stopped.status, 4) << stopped.output;
  EXPECT_NE(stopped.output.find("go on with --resume"), std::string::npos);
  const auto halfway = nlohmann::json::parse(read_file(work / "parts" / "summary.json"));
  EXPECT_EQ(halfway["stages"]["dem"], "stopped at the wall-time limit");
  EXPECT_LT(read_file(work / "parts" / "dem_statistics.csv").size(),
            read_file(work / "whole" / "dem_statistics.csv").size());

  const Result resumed = run_case(short_drum() + " --output parts --resume", work);
  ASSERT_EQ(resumed.status, 0) << resumed.output;
  EXPECT_EQ(read_file(work / "parts" / "dem_statistics.csv"),
            read_file(work / "whole" / "dem_statistics.csv"));
  for (const std::string file :
       {"observables.csv", "trajectories.csv", "forces_by_diameter.csv", "stress_yy_profile.csv",
        "stress_rr_profile.csv", "velocity_fields.h5", "particles.h5", "snapshots/rotation_0_0.h5",
        "snapshots/rotation_0_3.h5", "particles.xdmf"})
    EXPECT_EQ(read_file(work / "parts" / file), read_file(work / "whole" / file)) << file;
  const auto whole = nlohmann::json::parse(read_file(work / "whole" / "summary.json"));
  const auto parts = nlohmann::json::parse(read_file(work / "parts" / "summary.json"));
  EXPECT_TRUE(parts["dem"]["resumed"].get<bool>());
  for (const std::string key : {"steps", "rotations", "settling", "energy_J", "contacts",
                                "neighbor_list_builds", "largest_overlap_over_d_min"})
    EXPECT_EQ(parts["dem"][key], whole["dem"][key]) << key;
}

TEST(RunCaseRestart, ARunKilledAfterACheckpointResumesToTheSameEnd)
{
  const fs::path work = fresh_directory("restart_sigkill");
  ASSERT_EQ(run_case(short_drum(0.3) + " --output whole", work).status, 0);

  // Checkpoint at every output; kill the run with SIGKILL once one exists.
  const std::string command = "(cd '" + work.string() + "' && exec '" RUN_CASE_EXECUTABLE "' " +
                              short_drum(0.3) +
                              " --output killed --set 'Output/Checkpoint interval=0' "
                              "> /dev/null 2>&1) & echo $! > '" +
                              (work / "pid").string() + "'";
  ASSERT_EQ(std::system(command.c_str()), 0);
  const fs::path checkpoint = work / "killed" / "checkpoint.h5";
  for (int wait = 0; wait < 600 && !fs::exists(checkpoint); ++wait)
    std::system("sleep 0.05");
  ASSERT_TRUE(fs::exists(checkpoint));
  std::system("sleep 0.5");
  ASSERT_EQ(std::system(("kill -9 $(cat '" + (work / "pid").string() + "')").c_str()), 0)
      << "the run ended before it was killed";
  std::system("sleep 0.2");

  const Result resumed = run_case(short_drum(0.3) + " --output killed --resume", work);
  ASSERT_EQ(resumed.status, 0) << resumed.output;
  EXPECT_EQ(read_file(work / "killed" / "dem_statistics.csv"),
            read_file(work / "whole" / "dem_statistics.csv"));
  for (const std::string file :
       {"observables.csv", "trajectories.csv", "forces_by_diameter.csv", "stress_yy_profile.csv",
        "stress_rr_profile.csv", "velocity_fields.h5", "particles.h5", "snapshots/rotation_0_0.h5",
        "snapshots/rotation_0_3.h5", "particles.xdmf"})
    EXPECT_EQ(read_file(work / "killed" / file), read_file(work / "whole" / file)) << file;
}

namespace
{
  /// Starts short_drum(0.3) into @p work / @p name in the background (by
  /// shells with job control: a background job of one without ignores
  /// SIGINT); sends it @p signal once the drum turns (observables.csv
  /// exists) and returns its exit status and output.
  Result stop_with_signal(const fs::path &work, const std::string &name, const std::string &signal)
  {
    const fs::path log = work / (name + ".log"), pid = work / (name + ".pid"),
                   status = work / (name + ".status");
    const std::string script =
        "set -m; cd '" + work.string() + "' && { '" RUN_CASE_EXECUTABLE "' " + short_drum(0.3) +
        " --output " + name + " > '" + log.string() + "' 2>&1 & echo $! > '" + pid.string() +
        "'; wait $!; echo $? > '" + status.string() + "'; }";
    std::ofstream(work / (name + ".sh")) << script << '\n';
    const std::string command =
        "bash -c \"set -m; bash '" + (work / (name + ".sh")).string() + "' &\"";
    EXPECT_EQ(std::system(command.c_str()), 0);
    for (int wait = 0; wait < 2400 && !fs::exists(work / name / "observables.csv"); ++wait)
      std::system("sleep 0.05");
    EXPECT_TRUE(fs::exists(work / name / "observables.csv"));
    EXPECT_EQ(std::system(("kill -" + signal + " $(cat '" + pid.string() + "')").c_str()), 0)
        << "the run ended before the signal";
    for (int wait = 0; wait < 2400 && !fs::exists(status); ++wait)
      std::system("sleep 0.05");
    std::system("sleep 0.1");
    return {std::stoi("0" + read_file(status)), read_file(log)};
  }
} // namespace

// SIGTERM (a batch system's notice) or SIGINT (Ctrl-C) is a stop as at the
// wall-time limit: a checkpoint at the next output, exit status 4, the
// signal named; --resume then ends where the uninterrupted run ends.
TEST(RunCaseRestart, SigtermOrSigintStopsWithACheckpointAndExitStatusFour)
{
  const fs::path work = fresh_directory("restart_signals");
  ASSERT_EQ(run_case(short_drum(0.3) + " --output whole", work).status, 0);

  const Result terminated = stop_with_signal(work, "term", "TERM");
  ASSERT_EQ(terminated.status, 4) << terminated.output;
  EXPECT_NE(terminated.output.find("stopped by SIGTERM"), std::string::npos) << terminated.output;
  EXPECT_NE(terminated.output.find("--resume"), std::string::npos) << terminated.output;
  const auto stopped = nlohmann::json::parse(read_file(work / "term" / "summary.json"));
  EXPECT_EQ(stopped["stages"]["dem"], "stopped by SIGTERM");
  EXPECT_EQ(stopped["dem"]["stopped_by_signal"], "SIGTERM");
  EXPECT_LT(stopped["dem"]["rotations"].get<double>(), 0.3);
  EXPECT_TRUE(fs::exists(work / "term" / "checkpoint.h5"));

  const Result resumed = run_case(short_drum(0.3) + " --output term --resume", work);
  ASSERT_EQ(resumed.status, 0) << resumed.output;
  for (const std::string file : {"dem_statistics.csv", "observables.csv", "particles.h5"})
    EXPECT_EQ(read_file(work / "term" / file), read_file(work / "whole" / file)) << file;

  const Result interrupted = stop_with_signal(work, "int", "INT");
  ASSERT_EQ(interrupted.status, 4) << interrupted.output;
  EXPECT_NE(interrupted.output.find("stopped by SIGINT"), std::string::npos) << interrupted.output;
  EXPECT_EQ(nlohmann::json::parse(read_file(work / "int" / "summary.json"))["stages"]["dem"],
            "stopped by SIGINT");
}

TEST(RunCaseRestart, ResumeLeavesAFinishedRunAsItIs)
{
  const fs::path work = fresh_directory("restart_finished");
  ASSERT_EQ(run_case(short_drum() + " --output run", work).status, 0);
  std::map<std::string, std::string> before;
  for (const std::string file : {"summary.json", "parameters.prm", "dem_statistics.csv"})
    before[file] = read_file(work / "run" / file);
  const Result resumed = run_case(short_drum() + " --output run --resume", work);
  ASSERT_EQ(resumed.status, 0) << resumed.output;
  EXPECT_NE(resumed.output.find("is finished"), std::string::npos) << resumed.output;
  for (const auto &[file, text] : before)
    EXPECT_EQ(read_file(work / "run" / file), text) << file;
}

// A refused resume (a checkpoint of other parameters, a damaged one) writes
// nothing: the stopped run's files, its parameters.prm first, stay as they
// were, and the run still resumes afterwards.
TEST(RunCaseRestart, ARefusedResumeLeavesTheStoppedRunAsItWas)
{
  const fs::path work = fresh_directory("restart_refused_writes_nothing");
  ASSERT_EQ(run_case(short_drum() + " --output run --max-wall-time 0.5", work).status, 4);
  const auto stopped = test_support::contents_of(work / "run");
  ASSERT_EQ(stopped.count("parameters.prm"), 1u);
  expect_refused(
      run_case(short_drum() + " --output run --resume --set 'Sample/Random seed=2'", work),
      {"cannot resume from"});
  EXPECT_EQ(test_support::contents_of(work / "run"), stopped);

  const fs::path checkpoint = work / "run" / "checkpoint.h5";
  fs::copy_file(checkpoint, work / "checkpoint.h5");
  fs::resize_file(checkpoint, fs::file_size(checkpoint) / 2);
  const auto truncated = test_support::contents_of(work / "run");
  expect_refused(run_case(short_drum() + " --output run --resume", work), {"cannot resume from"});
  EXPECT_EQ(test_support::contents_of(work / "run"), truncated);

  fs::copy_file(work / "checkpoint.h5", checkpoint, fs::copy_options::overwrite_existing);
  EXPECT_EQ(run_case(short_drum() + " --output run --resume", work).status, 0);
}

// A set-up refused after the case was read (a periodic drum shorter than a
// pair of the largest particles can span) writes nothing: no folder where
// there was none, and with --overwrite the run in the folder stays whole.
TEST(RunCaseDem, ARefusedSetUpWritesNothing)
{
  const fs::path work = fresh_directory("dem_refused_writes_nothing");
  const std::string c = "'" + case_alpha5.string() +
                        "' --mode dem --preset ci --quiet --set 'Sample/Number of particles=300'";
  const std::string too_short = " --set 'DEM/Axial boundary=periodic' --set 'Drum/Length=8e-5'";
  expect_refused(run_case(c + " --output new" + too_short, work),
                 {"DEM/Axial boundary = periodic", "Drum/Length"});
  EXPECT_FALSE(fs::exists(work / "new"));

  ASSERT_EQ(run_case(c + " --output run --set 'Drum/Maximum settling time=0.002'"
                         " --set 'Drum/Rotations=0.01'",
                     work)
                .status,
            0);
  const auto earlier = test_support::contents_of(work / "run");
  expect_refused(run_case(c + " --output run --overwrite" + too_short, work),
                 {"DEM/Axial boundary = periodic"});
  EXPECT_EQ(test_support::contents_of(work / "run"), earlier);
}

// A checkpoint with one bit of a stored value flipped (still a readable
// HDF5 file) is refused on --resume, naming the file and its checksum, and
// the run's files stay as they were.
TEST(RunCaseRestart, ACheckpointWithAFlippedBitIsRefused)
{
  const fs::path work = fresh_directory("restart_flipped_bit");
  ASSERT_EQ(run_case(short_drum() + " --output run --max-wall-time 0.5", work).status, 4);
  const fs::path checkpoint = work / "run" / "checkpoint.h5";
  const double x = base::Hdf5Reader(checkpoint).read<double>("dem/particles/position").values[0];
  std::string bytes = read_file(checkpoint);
  const std::size_t at = bytes.find(std::string(reinterpret_cast<const char *>(&x), sizeof x));
  ASSERT_NE(at, std::string::npos);
  bytes[at] = static_cast<char>(bytes[at] ^ 1); // the last bit of the mantissa
  std::ofstream(checkpoint, std::ios::binary | std::ios::trunc) << bytes;
  ASSERT_NO_THROW(base::Hdf5Reader{checkpoint});

  const auto flipped = test_support::contents_of(work / "run");
  expect_refused(run_case(short_drum() + " --output run --resume", work),
                 {"cannot resume from run/checkpoint.h5", "checksum", "damaged"});
  EXPECT_EQ(test_support::contents_of(work / "run"), flipped);
}

TEST(RunCaseRestart, CheckpointsOfOtherParametersOrTruncatedOnesAreRefused)
{
  const fs::path work = fresh_directory("restart_refusals");
  ASSERT_EQ(run_case(short_drum() + " --output run --max-wall-time 0.5", work).status, 4);
  expect_refused(run_case(short_drum() + " --output run --resume --set 'Sample/Random seed=2'"
                                         " --set 'Drum/Froude number=0.3'",
                          work),
                 {"cannot resume from", "other parameters", "Sample/Random seed = 1 there, 2 now",
                  "Drum/Froude number = "});
  fs::resize_file(work / "run" / "checkpoint.h5",
                  fs::file_size(work / "run" / "checkpoint.h5") / 2);
  expect_refused(run_case(short_drum() + " --output run --resume", work),
                 {"cannot resume from", "truncated"});
  expect_refused(run_case(short_drum() + " --output empty --resume", work),
                 {"no checkpoint", "nothing to resume"});
}
