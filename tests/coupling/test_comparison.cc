// The comparison's measures of how the continuum's zone shares follow the
// DEM's, on series whose answers are known (issue 8).

#include <coupling/comparison_stage.h>

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

namespace
{
  namespace fs = std::filesystem;

  TEST(Comparison, GainsAndIndexDifferenceOfKnownSeries)
  {
    const fs::path folder = fs::temp_directory_path() / "drum_test_comparison";
    fs::create_directories(folder);
    // The DEM's columns as observables.csv writes them (header with units),
    // every 0.1 rotation from 0.1; the continuum's every 0.5 from 0.
    {
      std::ofstream dem(folder / "observables.csv");
      dem << "# step, rotations [1], zone D [1], radial segregation index [1]\n";
      for (int i = 1; i <= 20; ++i)
        dem << i << ", " << 0.1 * i << ", " << 0.5 + 0.025 * 0.1 * i << ", " << 0.25 * 0.1 * i
            << '\n';
      std::ofstream continuum(folder / "zone_shares.csv");
      continuum << "rotations,time_s,zone_D_share,radial_segregation_index\n";
      for (int i = 0; i <= 4; ++i)
        continuum << 0.5 * i << ',' << 0.1 * i << ',' << 0.5 + 0.03 * 0.5 * i << ','
                  << 0.25 * 0.5 * i + 0.05 << '\n';
    }
    const auto dem = coupling::read_share_series(folder / "observables.csv");
    const auto continuum = coupling::read_share_series(folder / "zone_shares.csv");
    fs::remove_all(folder);
    ASSERT_EQ(dem.rotations.size(), 20u);
    ASSERT_EQ(continuum.rotations.size(), 5u);
    const auto result = coupling::compare_share_series(dem, continuum);
    // Both cover 0.1 to 2 rotations: gains 0.025 * 1.9 and 0.03 * 1.9.
    EXPECT_NEAR(result["from_rotations"].get<double>(), 0.1, 1e-12);
    EXPECT_NEAR(result["to_rotations"].get<double>(), 2.0, 1e-12);
    EXPECT_NEAR(result["zone_D_gain_dem"].get<double>(), 0.025 * 1.9, 1e-12);
    EXPECT_NEAR(result["zone_D_gain_continuum"].get<double>(), 0.03 * 1.9, 1e-12);
    EXPECT_NEAR(result["zone_D_gain_relative_difference"].get<double>(), 0.2, 1e-12);
    // The index is 0.05 above the DEM's at the continuum's outputs from 0.5
    // on, whose final index is 0.5; at N_r = 0 the DEM's first value holds.
    EXPECT_NEAR(result["radial_index_final_dem"].get<double>(), 0.5, 1e-12);
    EXPECT_NEAR(result["radial_index_relative_l2_difference"].get<double>(), 0.05 / 0.5, 1e-12);
    // 90 % of the way from the first index to the last: 0.025 + 0.9 * 0.475
    // at N_r = 1.81 -> the first sample at or past it, 1.9 (DEM); the
    // continuum's 0.05 + 0.9 * 0.5 = 0.5 at N_r = 1.8 -> 2.
    EXPECT_NEAR(result["radial_index_time_to_90_percent_dem"].get<double>(), 1.9, 1e-12);
    EXPECT_NEAR(result["radial_index_time_to_90_percent_continuum"].get<double>(), 2.0, 1e-12);
  }

  TEST(Comparison, SeriesWithoutTheColumnsAreRefused)
  {
    const fs::path file = fs::temp_directory_path() / "drum_test_comparison_bad.csv";
    std::ofstream(file) << "rotations,zone_D_share\n0,0.5\n1,0.6\n";
    EXPECT_THROW(coupling::read_share_series(file), std::runtime_error);
    fs::remove(file);
  }
} // namespace
