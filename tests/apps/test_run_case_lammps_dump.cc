// run_case --mode fit --from a folder of LIGGGHTS dumps: the stored dump of
// the reference scene (tests/data/liggghts_drum_alpha5_n2000/README.md) is
// imported, measured (the seed's observables), coarse-grained, fitted, run
// through a short continuum and compared, and the numbers that follow from
// the dump come out.

#include <base/hdf5_file.h>

#include <tests/support/run_case_process.h>

#include <nlohmann/json.hpp>

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <numeric>
#include <sstream>
#include <string>

namespace
{
  namespace fs = std::filesystem;

  const fs::path case_alpha5 = fs::path(SOURCE_DIR) / "cases" / "drum_alpha5";
  const fs::path stored_dump =
      fs::path(SOURCE_DIR) / "tests" / "data" / "liggghts_drum_alpha5_n2000";

  /// The reference scene's drum and time base (its scene.json; README.md there).
  const std::string reference_scene = " --set 'LAMMPS dump/Time step=2e-8'"
                                      " --set 'LAMMPS dump/Rotation start step=0'"
                                      " --set 'LAMMPS dump/Drum diameter=0.000489292842639197'"
                                      " --set 'LAMMPS dump/Drum length=0.000195717137055679'"
                                      " --set 'LAMMPS dump/Angular velocity=70.7978512026875'";

  /// A coarse bed mesh, the kinematic fit and a tenth of a rotation of the
  /// continuum on 64 cells: the import and the stages, not their accuracy.
  const std::string short_stages = " --set 'Continuum/Model coefficients=kinematic fit'"
                                   " --set 'Coarse graining/Mesh refinements=2'"
                                   " --set 'Continuum/Mesh refinements=2'"
                                   " --set 'Continuum/Layer refinements=0'"
                                   " --set 'Continuum/Rotations=0.1'"
                                   " --set 'Continuum/Output interval=0.05'";

  using test_support::read_json;
  using test_support::run_case;

  fs::path fresh_directory(const std::string &name)
  {
    return test_support::fresh_directory("drum_lammps_dump_cli_" + name);
  }
} // namespace

TEST(RunCaseLammpsDump, FitsTheStoredLiggghtsDump)
{
  const fs::path work = fresh_directory("fit");
  const test_support::Result result =
      run_case("'" + case_alpha5.string() + "' --mode fit --from '" + stored_dump.string() +
                   "' --output out" + reference_scene + short_stages,
               work);
  ASSERT_EQ(result.status, 0) << result.output;
  // The import reports its progress as the other stages do.
  EXPECT_NE(result.output.find("Import: reading dumps 100.0%"), std::string::npos)
      << result.output;
  EXPECT_NE(result.output.find("Import: observables 100.0%"), std::string::npos)
      << result.output;
  const nlohmann::json summary = read_json(work / "out" / "summary.json");
  const nlohmann::json imported = read_json(work / "out" / "imported_dem" / "summary.json");

  // The dump: 2,000 particles of the scene's 5 diameters, 10 to 50 um.
  EXPECT_EQ(imported["dem"]["particles"], 2000);
  const auto diameters = imported["dem"]["size_classes"]["diameter_m"].get<std::vector<double>>();
  ASSERT_EQ(diameters.size(), 5u);
  for (std::size_t k = 0; k < 5; ++k)
    EXPECT_NEAR(diameters[k], 1e-5 * (k + 1), 1e-11) << k; // the dump's 6 digits
  const auto count = imported["dem"]["size_classes"]["count"].get<std::vector<long>>();
  EXPECT_EQ(std::accumulate(count.begin(), count.end(), 0L), 2000);

  // Two snapshots at 15 and 20 tau, each followed by three lagged ones 0.02
  // apart; tau = 88,748 steps is 0.02 periods less 1.1e-7 rotations, hence
  // N_r = 0.2999992 and 0.3999989 (1e-5 holds that, not a wrong step).
  const nlohmann::json &snapshots = summary["imported_dem"]["snapshots"];
  ASSERT_EQ(snapshots.size(), 2u);
  EXPECT_NEAR(snapshots[0]["rotations"].get<double>(), 0.30, 1e-5);
  EXPECT_NEAR(snapshots[1]["rotations"].get<double>(), 0.40, 1e-5);
  EXPECT_EQ(snapshots[0]["lagged"].size(), 3u);
  EXPECT_EQ(snapshots[1]["lagged"].size(), 3u);
  // The pair contacts of contacts.dump at those two steps (a collisional
  // bed: about one contact per ten particles).
  EXPECT_EQ(snapshots[0]["contacts"], 41);
  EXPECT_EQ(snapshots[1]["contacts"], 202);

  // The coarse-graining reads them as a DEM run: its mass check (the grid
  // integral of rho against the particles' mass) holds to the Lucy kernel's
  // quadrature error on a grid of w/4 (about 1e-6, docs/coarse_graining.md;
  // 3.1e-7 here), so 1e-5: one particle of d_min lost is 1.2e-4 of the solid.
  const nlohmann::json &coarse = summary["coarse_graining"];
  ASSERT_EQ(coarse["snapshots"].size(), 2u);
  EXPECT_EQ(coarse["snapshots"][0]["particles"], 2000);
  EXPECT_LT(std::abs(coarse["largest_mass_relative_error"].get<double>()), 1e-5);

  // The same check by hand: the cross-section's solid volume, sum of
  // nu h^2 over the nodes times the slab's length, against the sum of the
  // particle volumes of the imported snapshot.
  const base::Hdf5Reader fields(work / "out" / "fields" / "cross_section.h5");
  const double h = fields.read_attribute<double>("/", "spacing_m");
  const double slab = 2 * fields.read_attribute<double>("/", "slab_half_length_m");
  const std::vector<double> nu = fields.read<double>("snapshot_0/volume_fraction").values;
  const double grid_volume = std::accumulate(nu.begin(), nu.end(), 0.0) * h * h * slab;
  const base::Hdf5Reader first(work / "out" / "imported_dem" / "snapshots" / "rotation_0_0.h5");
  double particle_volume = 0;
  for (const double r : first.read<double>("particles/radius").values)
    particle_volume += 4 * M_PI / 3 * r * r * r;
  RecordProperty("grid_over_particle_volume_less_one",
                 std::to_string(1e6 * (grid_volume / particle_volume - 1)) + "e-6");
  EXPECT_NEAR(grid_volume / particle_volume, 1, 1e-5);

  // The kinematic fit of S on the imported fields (5.5e-6 m here, its 95 %
  // interval wide with two snapshots: only its sign and finiteness follow).
  const double s = summary["fit"]["kinematic"]["segregation_length_m"].get<double>();
  EXPECT_TRUE(std::isfinite(s) && s > 0) << s;
  EXPECT_EQ(summary["continuum"]["coefficients_source"], "kinematic fit");

  // The seed's observables of every dump from N_r = 0.30 on, measured as
  // this engine's runs are: the slabs of zones A, B (two) and C (two) hold
  // the whole bed, and zone D its inner half at the first dump.
  const nlohmann::json &observables = imported["dem"]["observables"];
  EXPECT_EQ(observables["samples"], 8);
  std::ifstream csv(work / "out" / "imported_dem" / "observables.csv");
  std::string line;
  std::getline(csv, line);
  std::vector<std::vector<double>> rows;
  while (std::getline(csv, line))
    {
      std::vector<double> row;
      std::istringstream fields(line);
      for (std::string field; std::getline(fields, field, ',');)
        row.push_back(std::stod(field));
      rows.push_back(row);
    }
  ASSERT_EQ(rows.size(), 8u);
  constexpr std::size_t rotations = 2, zone_a = 9, zone_b = 10, zone_c = 11, zone_d = 12;
  for (const auto &row : rows)
    EXPECT_NEAR(row[zone_a] + 2 * row[zone_b] + 2 * row[zone_c], 1, 1e-9) << row[rotations];
  EXPECT_NEAR(rows[0][zone_d], 0.5, 1.0 / 2000 + 1e-12);

  // The comparison runs on them: the DEM's gain of zone D over the
  // continuum's 0.1 rotations is the series' own, 0.30 to 0.40 (row 4).
  EXPECT_EQ(summary["stages"]["comparison"], "done");
  const nlohmann::json &compared = summary["comparison"]["continuum"];
  EXPECT_NEAR(compared["from_rotations"].get<double>(), 0.30, 1e-5);
  EXPECT_NEAR(compared["to_rotations"].get<double>(), 0.40, 1e-5);
  EXPECT_NEAR(rows[4][rotations], 0.40, 1e-5);
  EXPECT_NEAR(compared["zone_D_gain_dem"].get<double>(), rows[4][zone_d] - rows[0][zone_d], 1e-6);
}

TEST(RunCaseLammpsDump, DumpsWithoutTheDrumOrWithOtherClassesAreRefused)
{
  const fs::path work = fresh_directory("refusals");
  const std::string fit =
      "'" + case_alpha5.string() + "' --mode fit --quiet --from '" + stored_dump.string() + "'";
  test_support::Result result = run_case(fit + " --output a", work);
  EXPECT_EQ(result.status, 2) << result.output;
  EXPECT_NE(result.output.find("LAMMPS dump/Time step"), std::string::npos) << result.output;

  result =
      run_case(fit + " --output b --set 'Sample/Number of size classes=4'" + reference_scene, work);
  EXPECT_EQ(result.status, 2) << result.output;
  EXPECT_NE(result.output.find("holds 5 distinct diameters"), std::string::npos) << result.output;
}
