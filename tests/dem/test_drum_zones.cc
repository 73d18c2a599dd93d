// The one measure of the seed's zones (dem::BedZones) against the closed
// forms of a uniform disk of two classes: the small class fills r < R1, the
// large one R1 < r < R, both at unit number density, the bed uniform along
// the drum's length.

#include <dem/drum_zones.h>

#include <gtest/gtest.h>

#include <cmath>
#include <vector>

namespace
{
  constexpr double radius = 1, inner_radius = 0.6, centre_x = 0.3, centre_z = -0.2;
  constexpr double half_length = 0.5;

  /// The midpoint rule in polar coordinates about the disk's centre: exact
  /// for the share within a node boundary (the weight r is linear), O(h^2)
  /// for the mean distance; 5 points per slab along the length.
  struct DiskNumbers
  {
    int n_r = 400, n_theta = 400, n_y = 25;

    template <typename F>
    double number(F f, const std::vector<double> &class_weight) const
    {
      const double dr = radius / n_r, dtheta = 2 * M_PI / n_theta, dy = 2 * half_length / n_y;
      double sum = 0;
      for (int i = 0; i < n_r; ++i)
        {
          const double r = (i + 0.5) * dr;
          const double weight = class_weight[r < inner_radius ? 0 : 1] * r * dr * dtheta * dy;
          for (int j = 0; j < n_theta; ++j)
            {
              const double theta = (j + 0.5) * dtheta;
              for (int k = 0; k < n_y; ++k)
                sum += weight * f(centre_x + r * std::cos(theta), -half_length + (k + 0.5) * dy,
                                  centre_z + r * std::sin(theta));
            }
        }
      return sum;
    }
  };
} // namespace

TEST(BedZones, MeasureAUniformDiskOfTwoClassesAsItsClosedForms)
{
  const DiskNumbers numbers{400, 400, 5};
  const dem::BedZones<DiskNumbers> zones(numbers, 2);
  EXPECT_NEAR(zones.total(), M_PI * radius * radius * 2 * half_length, 1e-9);
  EXPECT_NEAR(zones.centroid_x(), centre_x, 1e-12);
  EXPECT_NEAR(zones.centroid_z(), centre_z, 1e-12);

  // Share within r: (r / R)^2, exact at node boundaries; half the bed within
  // R / sqrt(2), to the radial spacing.
  EXPECT_NEAR(zones.share_within(0.5), 0.25, 1e-12);
  EXPECT_NEAR(zones.radius_holding_half(), radius / std::sqrt(2.0), 1.0 / 400);

  // <rho> of a uniform annulus a < r < b: (2/3) (b^3 - a^3) / (b^2 - a^2).
  auto mean = [](double a, double b) {
    return 2.0 / 3 * (b * b * b - a * a * a) / (b * b - a * a);
  };
  const double expected =
      (mean(inner_radius, radius) - mean(0, inner_radius)) / mean(0, radius); // 0.625
  EXPECT_NEAR(zones.radial_segregation_index(), expected, 1e-4);

  // Five equal slabs: A holds a fifth, B and C a fifth per slab.
  const auto shares = zones.axial_shares(half_length);
  for (int zone = 0; zone < 3; ++zone)
    EXPECT_NEAR(shares[zone], 0.2, 1e-12) << zone;
}

TEST(BedZones, TheMiddleOfAnOddNumberOfClassesIsNeitherSmallNorLarge)
{
  EXPECT_EQ(dem::size_side(0, 3), dem::SizeSide::small);
  EXPECT_EQ(dem::size_side(1, 3), dem::SizeSide::middle);
  EXPECT_EQ(dem::size_side(2, 3), dem::SizeSide::large);
  EXPECT_EQ(dem::size_side(1, 4), dem::SizeSide::small);
  EXPECT_EQ(dem::size_side(2, 4), dem::SizeSide::large);
}
