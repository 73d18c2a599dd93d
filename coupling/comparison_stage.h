#pragma once

#include <nlohmann/json.hpp>

#include <filesystem>
#include <string>
#include <vector>

namespace coupling
{
  /// A time series of the zone shares, from the DEM's observables.csv or
  /// the continuum's zone_shares.csv.
  struct ShareSeries
  {
    std::vector<double> rotations, zone_d, radial_index;

    /// Linear interpolation of @p values at N_r = @p at (clamped to the ends).
    static double at(const std::vector<double> &rotations, const std::vector<double> &values,
                     double at);
  };

  /// Reads the columns "rotations", "zone D" and "radial segregation index" of
  /// the DEM's observables.csv ("# name [unit], ..." header) or rotations,
  /// zone_D_share and radial_segregation_index of zone_shares.csv.
  ShareSeries read_share_series(const std::filesystem::path &csv);

  /// How the continuum's series follows the DEM's: zone D's gain from the
  /// first to the last time both cover, and the L2 norm of the radial
  /// index's difference over the continuum's outputs in that span (to half a
  /// DEM sample), relative to the DEM's final index; the time to 90 % of
  /// each final radial index.
  nlohmann::json compare_share_series(const ShareSeries &dem, const ShareSeries &continuum);
} // namespace coupling
