// Sample/Start state: run_case turns the drum from a LAMMPS data file's
// packing, skipping filling and settling, and refuses a file the case cannot
// take (exit status 2, naming the file's line).

#include <tests/support/run_case_process.h>
#include <tests/support/scratch_files.h>

#include <dem/lammps_data.h>

#include <nlohmann/json.hpp>

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <string>

namespace
{
  namespace fs = std::filesystem;

  const fs::path case_alpha5 = fs::path(SOURCE_DIR) / "cases" / "drum_alpha5";
  // The flowing bed of the LIGGGHTS benchmark: 10,000 particles of the seed's
  // alpha = 5 classes, written by LIGGGHTS' write_data at a quarter rotation.
  const fs::path flowing_bed = fs::path(SOURCE_DIR) / "bench" / "data" / "flowing_alpha5_n10k.data";

  using test_support::expect_refused;
  using test_support::Result;
  using test_support::run_case;

  /// The benchmark scene's drum (bench/dem_vs_liggghts.py for N = 10,000 and
  /// alpha = 5: d_c = 0.837 mm, 2L = 0.4 d_c, the 96-segment shell), the
  /// seed's law at dt = 2e-8 s, and an output every 10 steps.
  std::string benchmark_drum(const fs::path &start, double rotations)
  {
    std::ostringstream text;
    text.precision(17);
    text << " --set 'Sample/Number of particles=10000' --set 'Sample/Start state=" << start.string()
         << "' --set 'Drum/Diameter=8.3667899179409312e-4'"
            " --set 'Drum/Length=3.3467159671763725e-4' --set 'DEM/Time step=2e-8'"
            " --set 'Output/Interval=2e-7' --set 'Drum/Rotations="
         << rotations << "'";
    return text.str();
  }

  /// Column @p column of the first data row of @p csv (lines starting with
  /// '#' are its header).
  double first_row_value(const fs::path &csv, int column)
  {
    std::istringstream lines(testing_support::read_file(csv));
    std::string line;
    while (std::getline(lines, line) && (line.empty() || line[0] == '#'))
      ;
    std::istringstream cells(line);
    std::string cell;
    for (int c = 0; c <= column; ++c)
      std::getline(cells, cell, ',');
    return std::stod(cell);
  }
} // namespace

TEST(RunCaseStartState, TurnsTheBenchmarksFlowingBedFromItsFileWithItsVelocities)
{
  const fs::path work = test_support::fresh_directory("drum_start_state_flowing");
  // 40 steps: four outputs.
  const double period = 2 * M_PI / std::sqrt(0.25 * 9.81 / 8.3667899179409312e-4);
  const Result result =
      run_case(case_alpha5.string() + " --mode dem --quiet --threads 1 --output run" +
                   benchmark_drum(flowing_bed, 40 * 2e-8 / period),
               work);
  ASSERT_EQ(result.status, 0) << result.output;

  const auto summary =
      nlohmann::json::parse(testing_support::read_file(work / "run" / "summary.json"));
  const auto &dem = summary.at("dem");
  EXPECT_EQ(dem.at("start_state"), flowing_bed.string());
  EXPECT_EQ(dem.at("settling").at("steps"), 0);
  EXPECT_EQ(dem.at("steps"), 40);
  EXPECT_EQ(dem.at("particles"), 10000);
  EXPECT_EQ(dem.at("lost_particles"), 0);

  // Every class holds the file's atoms of its type.
  const dem::LammpsData file = dem::read_lammps_data(flowing_bed);
  std::map<int, int> of_type;
  double kinetic_energy = 0;
  for (std::size_t i = 0; i < file.particles.size(); ++i)
    {
      ++of_type[file.particles.size_class[i]];
      const double d = 2 * file.particles.radius[i];
      kinetic_energy +=
          0.5 * 3500 * M_PI / 6 * d * d * d * file.particles.velocity[i].squaredNorm();
    }
  const auto &sample = dem.at("sample_distribution");
  ASSERT_EQ(sample.size(), 5u);
  for (int k = 0; k < 5; ++k)
    EXPECT_EQ(sample[k].at("count"), of_type[k]) << "class " << k;

  // Ten steps of 2e-8 s after the file's state, the kinetic energy is the
  // file's: gravity changes a speed of order 1 cm/s by 2e-6 m/s, and the few
  // contacts (coordination 0.2) exchange little in that time.
  const double first = first_row_value(work / "run" / "dem_statistics.csv", 4);
  EXPECT_NEAR(first / kinetic_energy, 1.0, 0.01)
      << first << " J against the file's " << kinetic_energy << " J";
}

TEST(RunCaseStartState, RefusesASphereOutsideTheDrumNamingTheFilesLineAndWritesNothing)
{
  const fs::path work = test_support::fresh_directory("drum_start_state_outside");
  // The flowing bed with its first atom moved outside the drum.
  std::istringstream lines(testing_support::read_file(flowing_bed));
  std::ofstream edited(work / "outside.data");
  std::string line;
  int number = 0, moved_line = 0;
  bool in_atoms = false;
  while (std::getline(lines, line))
    {
      ++number;
      if (line.rfind("Atoms", 0) == 0)
        in_atoms = true;
      else if (in_atoms && moved_line == 0 && !line.empty())
        {
          std::istringstream words(line);
          std::string id, type, diameter, density;
          words >> id >> type >> diameter >> density;
          line = id + " " + type + " " + diameter + " " + density + " 0 0 4.5e-4 0 0 0";
          moved_line = number;
        }
      edited << line << '\n';
    }
  edited.close();
  const Result result = run_case(case_alpha5.string() + " --mode dem --quiet --output run" +
                                     benchmark_drum(work / "outside.data", 0.01),
                                 work);
  expect_refused(
      result, {"outside.data:" + std::to_string(moved_line) + ": atom", "beyond the case's drum"});
  EXPECT_FALSE(fs::exists(work / "run")) << "a refusal writes nothing";
}
