#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <vector>

namespace dem
{
  /// Which side of the size distribution a class is on for the radial
  /// segregation index: the classes below the middle one (2k + 1 < n) are
  /// small, those above it large; with an odd number of classes the middle
  /// one is neither.
  enum class SizeSide
  {
    small,
    middle,
    large
  };
  inline SizeSide size_side(std::size_t size_class, std::size_t n_classes)
  {
    return 2 * size_class + 1 < n_classes   ? SizeSide::small
           : 2 * size_class + 1 > n_classes ? SizeSide::large
                                            : SizeSide::middle;
  }

  /// 1 / v_k = 6 / (pi d_k^3) per class: what turns a class's volume
  /// fraction into its number density, for measuring fields by number.
  inline std::vector<double> numbers_per_solid_volume(const std::vector<double> &diameters)
  {
    std::vector<double> inverse_volume;
    for (const double d : diameters)
      inverse_volume.push_back(6 / (M_PI * std::pow(d, 3)));
    return inverse_volume;
  }

  /// The seed's zones of a drum's bed (docs/output_format.md, "The seed's
  /// observables"), measured on any number density of the size classes:
  /// the bed's centroid in the X-Z plane, the share of the particles within a
  /// distance of it (zone D), the radial segregation index
  /// (<rho>_large - <rho>_small) / <rho> with rho the distance to the
  /// centroid, and the shares of the five slabs of the length C|B|A|B|C
  /// (zones A, B, C).
  ///
  /// The one measure for the particles of a DEM run, the coarse-grained
  /// fields on a grid and the continuum's finite-element fields. Each gives a
  /// @p Numbers with
  /// `double number(F f, const std::vector<double> &class_weight) const`,
  /// the sum over the classes of class_weight[k] times the integral of
  /// f(x, y, z) n_k (for particles, the sum of f over the particles weighted
  /// by their class's weight).
  template <typename Numbers>
  class BedZones
  {
  public:
    BedZones(const Numbers &numbers, std::size_t n_classes)
        : numbers(numbers)
        , all(n_classes, 1.0)
        , small(n_classes, 0.0)
        , large(n_classes, 0.0)
    {
      for (std::size_t k = 0; k < n_classes; ++k)
        {
          small[k] = size_side(k, n_classes) == SizeSide::small;
          large[k] = size_side(k, n_classes) == SizeSide::large;
        }
      bed_total = numbers.number([](double, double, double) { return 1.0; }, all);
      x_centroid = numbers.number([](double x, double, double) { return x; }, all) / bed_total;
      z_centroid = numbers.number([](double, double, double z) { return z; }, all) / bed_total;
    }

    double total() const { return bed_total; }
    double centroid_x() const { return x_centroid; }
    double centroid_z() const { return z_centroid; }

    /// rho, the distance from the centroid in the X-Z plane.
    double distance(double x, double z) const { return std::hypot(x - x_centroid, z - z_centroid); }

    /// The share of the bed within @p radius of the centroid: zone D's.
    double share_within(double radius) const
    {
      return numbers.number(
                 [this, radius](double x, double, double z) {
                   return distance(x, z) < radius ? 1.0 : 0.0;
                 },
                 all) /
             bed_total;
    }

    /// The radius within which half the bed lies (zone D's at the start),
    /// by bisection between 0 and four times the mean distance.
    double radius_holding_half() const
    {
      double low = 0, high = 4 * mean_distance(all);
      for (int i = 0; i < 50; ++i)
        {
          const double r = 0.5 * (low + high);
          (share_within(r) < 0.5 ? low : high) = r;
        }
      return 0.5 * (low + high);
    }

    /// (<rho>_large - <rho>_small) / <rho>: positive when the large
    /// particles lie farther out. NaN when a side has none.
    double radial_segregation_index() const
    {
      return (mean_distance(large) - mean_distance(small)) / mean_distance(all);
    }

    /// The shares of zones A (the middle fifth of the length), B (the two
    /// fifths beside it, one slab's share) and C (the two end fifths, one
    /// slab's share) of a drum of length 2 @p half_length centred on y = 0.
    std::array<double, 3> axial_shares(double half_length) const
    {
      std::array<double, 5> slab{};
      for (int s = 0; s < 5; ++s)
        slab[s] = numbers.number(
            [half_length, s](double, double y, double) {
              const int of_y =
                  std::isfinite(y)
                      ? std::clamp(int(std::floor((y + half_length) / (0.4 * half_length))), 0, 4)
                      : 0;
              return of_y == s ? 1.0 : 0.0;
            },
            all);
      return {{slab[2] / bed_total, 0.5 * (slab[1] + slab[3]) / bed_total,
               0.5 * (slab[0] + slab[4]) / bed_total}};
    }

  private:
    double mean_distance(const std::vector<double> &class_weight) const
    {
      return numbers.number([this](double x, double, double z) { return distance(x, z); },
                            class_weight) /
             numbers.number([](double, double, double) { return 1.0; }, class_weight);
    }

    const Numbers &numbers;
    std::vector<double> all, small, large;
    double bed_total = 0, x_centroid = 0, z_centroid = 0;
  };
} // namespace dem
