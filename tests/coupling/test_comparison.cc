// The comparison's measures of how the continuum's zone shares follow the
// DEM's, on series whose answers are known (docs/fit.md).

#include <coupling/comparison_stage.h>

#include <gtest/gtest.h>

#include <cmath>

#include <filesystem>
#include <fstream>
#include <iostream>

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
    // The last quarter of 0.1 to 2 starts at 1.525: the DEM's samples 1.6 to
    // 2 (mean at 1.8), the continuum's at 2 alone.
    EXPECT_NEAR(result["final_window_from_rotations"].get<double>(), 1.525, 1e-12);
    EXPECT_NEAR(result["zone_D_gain_windowed_dem"].get<double>(), 0.025 * 1.7, 1e-12);
    EXPECT_NEAR(result["zone_D_gain_windowed_continuum"].get<double>(), 0.03 * 1.9, 1e-12);
    EXPECT_NEAR(result["radial_index_final_mean_dem"].get<double>(), 0.25 * 1.8, 1e-12);
    EXPECT_NEAR(result["radial_index_relative_l2_difference_to_final_mean"].get<double>(),
                0.05 / (0.25 * 1.8), 1e-12);
    EXPECT_NEAR(result["radial_index_time_to_90_percent_dem"].get<double>(), 1.9, 1e-12);
    EXPECT_NEAR(result["radial_index_time_to_90_percent_continuum"].get<double>(), 2.0, 1e-12);
    // Straight lines: nothing fluctuates about their trend.
    EXPECT_NEAR(result["radial_index_fluctuation_dem"].get<double>(), 0, 1e-12);
    EXPECT_NEAR(result["zone_D_fluctuation_dem"].get<double>(), 0, 1e-12);
  }

  // A DEM index that rises linearly and fluctuates by +-0.02 about that
  // line: a continuum that follows the line exactly is 0.02 away in L2,
  // which the floor gives, relative to the final mean index.
  TEST(Comparison, FloorOfTheIndexDifferenceIsTheDemsFluctuation)
  {
    coupling::ShareSeries dem, continuum;
    const auto trend = [](double rotations) { return 0.3 + 0.01 * rotations; };
    for (int i = 0; i <= 400; ++i)
      {
        const double rotations = 0.05 * i;
        dem.rotations.push_back(rotations);
        dem.radial_index.push_back(trend(rotations) + (i % 2 == 0 ? 0.02 : -0.02));
        dem.zone_d.push_back(0.5 + (i % 2 == 0 ? 0.01 : -0.01));
        continuum.rotations.push_back(rotations);
        continuum.radial_index.push_back(trend(rotations));
        continuum.zone_d.push_back(0.5);
      }
    const auto result = coupling::compare_share_series(dem, continuum);
    // The window is N_r 15 to 20: 101 samples, 51 above the line and 50
    // below, so the fitted line is off the trend by O(1e-4); the rms about
    // it over n - 2 = 99 degrees of freedom is 0.02 sqrt(101 / 99).
    const double inflation = std::sqrt(101.0 / 99.0);
    EXPECT_NEAR(result["radial_index_fluctuation_dem"].get<double>(), 0.02 * inflation, 1e-5);
    EXPECT_NEAR(result["zone_D_fluctuation_dem"].get<double>(), 0.01 * inflation, 1e-5);
    const double final_mean = result["radial_index_final_mean_dem"].get<double>();
    EXPECT_NEAR(final_mean, trend(17.5), 1e-3);
    EXPECT_NEAR(result["radial_index_relative_l2_floor"].get<double>(),
                0.02 * inflation / final_mean, 1e-4);
    // The continuum on the trend is at the floor, to the same 1 %.
    EXPECT_NEAR(result["radial_index_relative_l2_difference_to_final_mean"].get<double>(),
                0.02 / final_mean, 1e-9);
  }

  // Zones A, B and C are compared where both series have them (the DEM's
  // observables and a 3-D continuum's zone shares), and said to be missing
  // otherwise.
  TEST(Comparison, AxialZonesWhereBothSeriesHaveThem)
  {
    const fs::path folder = fs::temp_directory_path() / "drum_test_comparison_axial";
    fs::create_directories(folder);
    {
      std::ofstream dem(folder / "observables.csv");
      dem << "# rotations [1], zone A [1], zone B [1], zone C [1], zone D [1], "
             "radial segregation index [1]\n";
      for (int i = 0; i <= 10; ++i)
        dem << 0.1 * i << ", " << 0.2 + 0.01 * i << ", 0.2, " << 0.2 - 0.01 * i << ", 0.5, "
            << 0.01 * i << '\n';
      std::ofstream three(folder / "zone_shares_3d.csv");
      std::ofstream two(folder / "zone_shares_2d.csv");
      three << "rotations,zone_D_share,radial_segregation_index,zone_A_share,zone_B_share,"
               "zone_C_share\n";
      two << "rotations,zone_D_share,radial_segregation_index\n";
      for (int i = 0; i <= 2; ++i)
        {
          three << 0.5 * i << ",0.5," << 0.05 * i << ',' << 0.2 + 0.02 * i << ",0.2,0.2\n";
          two << 0.5 * i << ",0.5," << 0.05 * i << '\n';
        }
    }
    const auto dem = coupling::read_share_series(folder / "observables.csv");
    const auto three = coupling::read_share_series(folder / "zone_shares_3d.csv");
    const auto two = coupling::read_share_series(folder / "zone_shares_2d.csv");
    fs::remove_all(folder);
    ASSERT_EQ(dem.axial_zones.size(), 11u);
    EXPECT_TRUE(two.axial_zones.empty());
    const auto result = coupling::compare_share_series(dem, three);
    // From 0 to 1 rotation: zone A gains 0.1 (DEM) and 0.04 (continuum),
    // zone C loses 0.1 in the DEM; the last quarter's mean of the DEM's
    // zone A (samples 0.8 to 1) is 0.29.
    const auto &a = result["axial_zones"]["A"];
    EXPECT_NEAR(a["gain_dem"].get<double>(), 0.1, 1e-12);
    EXPECT_NEAR(a["gain_continuum"].get<double>(), 0.04, 1e-12);
    EXPECT_NEAR(a["final_mean_dem"].get<double>(), 0.29, 1e-12);
    EXPECT_NEAR(result["axial_zones"]["C"]["gain_dem"].get<double>(), -0.1, 1e-12);
    EXPECT_NEAR(result["axial_zones"]["B"]["gain_continuum"].get<double>(), 0.0, 1e-12);
    EXPECT_TRUE(coupling::compare_share_series(dem, two)["axial_zones"].is_string());
  }

  /// Three classes on a disk of radius 1 mm in a 81 x 81 grid: mixed
  /// uniformly, or the small class inside r < 0.5 mm and the large outside.
  coupling::CoarseGrainedFields disk(bool segregated)
  {
    coupling::CoarseGrainedFields fields;
    fields.grid.origin = {-1e-3, -1e-3};
    fields.grid.spacing = 2.5e-5;
    fields.grid.n = {81, 81};
    fields.n_classes = 3;
    fields.class_volume_fraction.assign(3 * fields.grid.n_nodes(), 0);
    for (std::size_t node = 0; node < fields.grid.n_nodes(); ++node)
      {
        const double x = -1e-3 + double(node / 81) * 2.5e-5, z = -1e-3 + double(node % 81) * 2.5e-5;
        const double r = std::hypot(x, z);
        if (r > 1e-3)
          continue;
        for (int k = 0; k < 3; ++k)
          fields.class_volume_fraction[3 * node + k] = !segregated                ? 0.2
                                                       : k == 1                   ? 0.2
                                                       : (k == 0) == (r < 0.5e-3) ? 0.4
                                                                                  : 0.0;
      }
    return fields;
  }

  TEST(Comparison, ZoneSharesOfFieldsOnADisk)
  {
    const std::vector<double> diameters{10e-6, 20e-6, 30e-6};
    const auto mixed = coupling::field_share_series({disk(false), disk(false)}, {0, 1}, diameters);
    // Zone D holds half by construction (to the grid's steps), and a uniform
    // mixture has no radial segregation.
    EXPECT_NEAR(mixed.zone_d[0], 0.5, 0.01);
    EXPECT_EQ(mixed.zone_d[1], mixed.zone_d[0]);
    EXPECT_NEAR(mixed.radial_index[0], 0, 1e-12);
    // Small inside r < R/2, large outside: mean distances R/3 (the inner
    // disk) and 7R/9 (the ring); all classes by number, with the numbers
    // 0.4 / 1, 0.2 / 8 and 0.4 / 27 per unit of pi d_0^3 / 6 over the areas
    // pi R^2 / 4, pi R^2 and 3 pi R^2 / 4:
    // <rho> = (0.1 R/3 + 0.025 2R/3 + 0.0111 7R/9) / 0.1361 = 0.4308 R,
    // so the index is (7/9 - 1/3) / 0.4308 = 1.032, to the grid's R/40.
    const auto segregated =
        coupling::field_share_series({disk(false), disk(true)}, {0, 1}, diameters);
    std::cout << "segregated disk: radial index " << segregated.radial_index[1]
              << " (1.032 exact), zone D " << segregated.zone_d[1] << '\n';
    EXPECT_NEAR(segregated.radial_index[1], 1.032, 0.03);
    EXPECT_NE(segregated.zone_d[1], segregated.zone_d[0]);
  }

  TEST(Comparison, SeriesWithoutTheColumnsAreRefused)
  {
    const fs::path file = fs::temp_directory_path() / "drum_test_comparison_bad.csv";
    std::ofstream(file) << "rotations,zone_D_share\n0,0.5\n1,0.6\n";
    EXPECT_THROW(coupling::read_share_series(file), std::runtime_error);
    fs::remove(file);
  }
} // namespace
