#pragma once

#include <coupling/coarse_graining.h>

#include <nlohmann/json.hpp>

#include <array>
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
    /// Zones A, B and C (the axial slabs), where the series has them: the
    /// DEM's always, the continuum's in 3-D.
    std::vector<std::array<double, 3>> axial_zones;

    /// Linear interpolation of @p values at N_r = @p at (clamped to the ends).
    static double at(const std::vector<double> &rotations, const std::vector<double> &values,
                     double at);
  };

  /// Zone D's share and the radial segregation index of coarse-grained
  /// cross-sections, computed as the continuum's are from its
  /// concentrations: by number, n_k = nu_k / (pi d_k^3 / 6) at each node;
  /// zone D the disk around the number centroid whose radius holds half of
  /// the particles in the first snapshot; the index (<rho>_large -
  /// <rho>_small) / <rho>, rho the distance to the centroid, the classes below
  /// the middle one small and those above large. The particles' own indices
  /// are not smoothed by the kernel; these are, as the continuum's initial
  /// condition is, so the two compare like with like.
  ShareSeries field_share_series(const std::vector<CoarseGrainedFields> &snapshots,
                                 const std::vector<double> &rotations,
                                 const std::vector<double> &diameters);

  /// Reads the columns "rotations", "zone D" and "radial segregation index"
  /// (and "zone A", "zone B", "zone C" if all three are there) of the DEM's
  /// observables.csv ("# name [unit], ..." header) or rotations,
  /// zone_D_share, radial_segregation_index (zone_A_share ... in 3-D) of
  /// zone_shares.csv.
  ShareSeries read_share_series(const std::filesystem::path &csv);

  /// How the continuum's series follows the DEM's: zone D's gain from the
  /// first to the last time both cover, and the L2 norm of the radial
  /// index's difference over the continuum's outputs in that span (to half a
  /// DEM sample), relative to the DEM's final index; the time to 90 % of
  /// each final radial index. The same gain and L2 norm with "final" the
  /// mean over the last quarter of the span (the "windowed" and
  /// "final_mean" entries), which a fluctuating DEM series needs. Where both
  /// series have zones A, B and C, "axial_zones" gives each one's gains the
  /// same two ways and its final means. The DEM's rms fluctuation of the
  /// index and of zone D about their straight-line trend over that last
  /// quarter, and the first relative to the DEM's final mean index (the
  /// "relative_l2_floor": the L2 difference to expect of a curve that
  /// follows the trend exactly, the best a deterministic model can do).
  nlohmann::json compare_share_series(const ShareSeries &dem, const ShareSeries &continuum);
} // namespace coupling
