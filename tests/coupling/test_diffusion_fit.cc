// The kinematic fit of the diffusion coefficient A in D = A gammadot dbar^2
// recovers the A0 that moved its particles, through 5 % noise (docs/fit.md).

#include <coupling/diffusion_fit.h>

#include <gtest/gtest.h>

#include <cmath>
#include <iostream>
#include <random>

namespace
{
  using coupling::CoarseGrainedFields;
  using coupling::DisplacementRecord;

  constexpr double spacing = 1e-5;        // [m]
  constexpr std::size_t nx = 40, nz = 20; // nodes
  const std::vector<double> diameters{1e-5, 2e-5, 3e-5};
  const std::array<double, 2> e{{std::sin(0.3), std::cos(0.3)}};

  double shear_rate_at(double x, double z)
  {
    return z > 0.5 * (nz - 1) * spacing ? 30 + 70 * x / ((nx - 1) * spacing) : 0.0;
  }

  /// Classes stratified along z, so that dbar varies across the layer.
  std::array<double, 3> concentrations_at(double z)
  {
    const double s = z / ((nz - 1) * spacing);
    std::array<double, 3> c{{1.0 + s, 1.0, 2.0 - s}};
    const double total = c[0] + c[1] + c[2];
    for (double &value : c)
      value /= total;
    return c;
  }

  double mean_diameter_at(double z)
  {
    const auto c = concentrations_at(z);
    return c[0] * diameters[0] + c[1] * diameters[1] + c[2] * diameters[2];
  }

  /// The mixture moves along x at 1 mm/s and along e at 0.5 + 2 x/L mm/s.
  Eigen::Vector3d flow_at(double x)
  {
    const double along_e = 5e-4 + 2e-3 * x / ((nx - 1) * spacing);
    return Eigen::Vector3d(1e-3, 0, 0) + along_e * Eigen::Vector3d(e[0], 0, e[1]);
  }

  /// The cross-section of 40 x 20 nodes (first axis slowest), nu = 0.6, a
  /// flowing layer in its upper half whose gammadot, 30/s to 100/s along x,
  /// has 5 % noise.
  CoarseGrainedFields synthetic_fields(std::mt19937_64 &random)
  {
    std::normal_distribution<double> noise(0, 0.05);
    CoarseGrainedFields fields;
    fields.grid.origin = {0, 0};
    fields.grid.spacing = spacing;
    fields.grid.n = {nx, nz};
    fields.n_classes = 3;
    const std::size_t nodes = fields.grid.n_nodes();
    fields.volume_fraction.assign(nodes, 0.6);
    fields.class_volume_fraction.assign(nodes * 3, 0);
    fields.class_volume_flux.assign(nodes * 9, 0);
    fields.shear_rate.assign(nodes, 0);
    for (std::size_t i = 0; i < nx; ++i)
      for (std::size_t k = 0; k < nz; ++k)
        {
          const std::size_t node = i * nz + k;
          const double x = i * spacing, z = k * spacing;
          fields.shear_rate[node] = shear_rate_at(x, z) * (1 + noise(random));
          const auto c = concentrations_at(z);
          const Eigen::Vector3d u = flow_at(x);
          for (int j = 0; j < 3; ++j)
            {
              fields.class_volume_fraction[node * 3 + j] = 0.6 * c[j];
              for (int a = 0; a < 3; ++a)
                fields.class_volume_flux[3 * (node * 3 + j) + a] = 0.6 * c[j] * u[a];
            }
        }
    return fields;
  }

  /// 20,000 particles in the layer, moved over three lags of 1 ms by the
  /// mean flow, a drift along e of their class (-0.5, 0, 0.5 mm/s: the
  /// segregation the fit must not take for spread) and a random walk along e
  /// of D = A0 gammadot dbar^2 at where they are, in substeps of 0.1 ms;
  /// their positions carry noise of 5 % of the first lag's rms step.
  DisplacementRecord synthetic_record(double a0, std::mt19937_64 &random)
  {
    DisplacementRecord record;
    record.fields = synthetic_fields(random);
    std::uniform_real_distribution<double> uniform(0, 1);
    std::uniform_int_distribution<int> size_class(0, 2);
    std::normal_distribution<double> normal(0, 1);
    const double length = (nx - 1) * spacing, height = (nz - 1) * spacing;
    const double lag = 1e-3, substep = 1e-4;
    const double typical_step = std::sqrt(2 * a0 * 65 * std::pow(2e-5, 2) * lag);
    std::vector<Eigen::Vector3d> exact;
    for (int p = 0; p < 20000; ++p)
      {
        exact.emplace_back((0.05 + 0.9 * uniform(random)) * length, 0,
                           (0.55 + 0.4 * uniform(random)) * height);
        record.size_class.push_back(size_class(random));
      }
    auto measured = [&](const std::vector<Eigen::Vector3d> &positions) {
      std::vector<Eigen::Vector3d> noisy = positions;
      for (Eigen::Vector3d &x : noisy)
        x += 0.05 * typical_step * Eigen::Vector3d(normal(random), 0, normal(random));
      return noisy;
    };
    record.start = measured(exact);
    const Eigen::Vector3d normal_direction(e[0], 0, e[1]);
    for (int j = 1; j <= 3; ++j)
      {
        for (int s = 0; s < 10; ++s)
          for (std::size_t p = 0; p < exact.size(); ++p)
            {
              Eigen::Vector3d &x = exact[p];
              const double d =
                  a0 * shear_rate_at(x.x(), x.z()) * std::pow(mean_diameter_at(x.z()), 2);
              const double drift = 5e-4 * (record.size_class[p] - 1);
              x += (flow_at(x.x()) + drift * normal_direction) * substep +
                   std::sqrt(2 * d * substep) * normal(random) * normal_direction;
            }
        record.lags.push_back(j * lag);
        record.later.push_back(measured(exact));
      }
    return record;
  }
} // namespace

// Ten fits, each to four records: every one within 10 % of A0, and the 95 %
// intervals (Student's t over the four records) holding A0 at least 8 times
// in 10 (the chance of fewer at a true 95 % coverage is 1 %).
TEST(DiffusionFit, RecoversTheDiffusionCoefficientThroughNoise)
{
  const double a0 = 0.05;
  std::mt19937_64 random(2026);
  int covered = 0;
  double worst = 0;
  for (int fit_number = 0; fit_number < 10; ++fit_number)
    {
      std::vector<DisplacementRecord> records;
      for (int r = 0; r < 4; ++r)
        records.push_back(synthetic_record(a0, random));
      const coupling::DiffusionFit fit =
          coupling::fit_diffusion_coefficient(records, records.front().fields, diameters, e);
      const double a = fit.coefficient.slope;
      worst = std::max(worst, std::abs(a / a0 - 1));
      EXPECT_NEAR(a, a0, 0.1 * a0);
      covered += fit.coefficient.low <= a0 && a0 <= fit.coefficient.high;
      EXPECT_EQ(fit.bins.size(), 8u);
      // A random walk with noise only at the ends: diffusive, but for the
      // noise's constant share (1/400 of the first lag's variance).
      EXPECT_NEAR(fit.growth_exponent, 1.0, 0.05);
    }
  std::cout << "[ measured ] A: largest relative error " << worst << ", A0 in " << covered
            << "/10 intervals\n";
  EXPECT_GE(covered, 8);
}

// The classes' drifts and the mean flow are no diffusion: without the random
// walk the fit finds A below 1e-3 (A0 = 0.05 above), the trapezoidal rule's
// error in the mean flow's displacement the only spread left.
TEST(DiffusionFit, SeesNoDiffusionInDriftAndMeanFlowAlone)
{
  std::mt19937_64 random(7);
  std::vector<DisplacementRecord> records;
  for (int r = 0; r < 2; ++r)
    {
      DisplacementRecord record = synthetic_record(0.05, random);
      // Replace the walk by the deterministic motion alone, without noise.
      const Eigen::Vector3d n(e[0], 0, e[1]);
      std::vector<Eigen::Vector3d> x = record.start;
      for (std::size_t j = 0; j < record.lags.size(); ++j)
        {
          for (std::size_t p = 0; p < x.size(); ++p)
            x[p] = record.start[p] +
                   (flow_at(record.start[p].x()) + 5e-4 * (record.size_class[p] - 1) * n) *
                       record.lags[j];
          record.later[j] = x;
        }
      records.push_back(std::move(record));
    }
  const coupling::DiffusionFit fit =
      coupling::fit_diffusion_coefficient(records, records.front().fields, diameters, e);
  std::cout << "[ measured ] A from drift alone: " << fit.coefficient.slope << '\n';
  EXPECT_LT(std::abs(fit.coefficient.slope), 1e-3);
}
