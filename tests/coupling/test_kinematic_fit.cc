// The kinematic fit of the segregation length S recovers the S0 that made
// its fields, through 5 % noise, for both closures, and the per-class
// closure's profile that made them (docs/fit.md). What it does with the
// model's diffusion is tested against the continuum solver's own steady
// balance in test_kinematic_fit_diffusion.cc.

#include <coupling/kinematic_fit.h>

#include <gtest/gtest.h>

#include <cmath>
#include <iostream>
#include <random>

namespace
{
  using continuum::SegregationClosure;
  using coupling::CoarseGrainedFields;

  /// The synthetic fields below move at w_k with no diffusive part: A = 0.
  constexpr double no_diffusion = 0;

  /// A cross-section of 40 x 20 nodes with nu = 0.6, a flowing layer in its
  /// upper half (gammadot = 50/s there, 0 below; the mask takes it), the
  /// classes stratified along z, the mixture moving along x, and each class
  /// at the model's velocity w_k = S0 x_k along e = (sin 0.3, cos 0.3) plus
  /// Gaussian noise of 5 % of the rms of w; with a @p profile sigma_k [m],
  /// at w_k = gammadot (sigma_k - sum_j c_j sigma_j) instead.
  /// @p unit_noise: the noise's values over its standard deviation, one per
  /// node and class (classes fastest); empty: independent, from @p seed.
  CoarseGrainedFields synthetic_fields(const std::vector<double> &diameters,
                                       SegregationClosure closure, double s0,
                                       const std::array<double, 2> &e, std::uint64_t seed,
                                       const std::vector<double> &profile = {},
                                       const std::vector<double> &unit_noise = {})
  {
    const int n = static_cast<int>(diameters.size());
    CoarseGrainedFields fields;
    fields.grid.origin = {0, 0};
    fields.grid.spacing = 1e-5;
    fields.grid.n = {40, 20};
    fields.n_classes = n;
    const std::size_t nodes = fields.grid.n_nodes();
    fields.volume_fraction.assign(nodes, 0.6);
    fields.class_volume_fraction.assign(nodes * n, 0);
    fields.class_volume_flux.assign(3 * nodes * n, 0);
    fields.shear_rate.assign(nodes, 0);
    std::vector<std::vector<double>> velocity(nodes, std::vector<double>(n));
    double squares = 0;
    for (std::size_t node = 0; node < nodes; ++node)
      {
        const double x = double(node % 40) / 39, z = double(node / 40) / 19;
        fields.shear_rate[node] = z > 0.5 ? 50.0 : 0.0;
        std::vector<double> c(n);
        double total = 0;
        for (int k = 0; k < n; ++k)
          total += c[k] = std::exp((k - 0.5 * (n - 1)) * (z - 0.5) + 0.3 * std::sin(7 * x + k));
        double mean_log = 0, mean_profile = 0;
        for (int k = 0; k < n; ++k)
          {
            mean_log += (c[k] /= total) * std::log(diameters[k]);
            mean_profile += profile.empty() ? 0.0 : c[k] * profile[k];
          }
        for (int k = 0; k < n; ++k)
          {
            fields.class_volume_fraction[node * n + k] = 0.6 * c[k];
            const double term = !profile.empty() ? (profile[k] - mean_profile) / s0
                                : closure == SegregationClosure::bidisperse
                                    ? (k == 1 ? 1.0 : -1.0) * (1 - c[k])
                                    : std::log(diameters[k]) - mean_log;
            velocity[node][k] = s0 * fields.shear_rate[node] * term;
            if (z > 0.5)
              squares += velocity[node][k] * velocity[node][k];
          }
      }
    const double noise = 0.05 * std::sqrt(squares / (nodes / 2 * n));
    std::mt19937_64 random(seed);
    std::normal_distribution<double> normal(0, noise);
    for (std::size_t node = 0; node < nodes; ++node)
      for (int k = 0; k < n; ++k)
        {
          const double w = velocity[node][k] +
                           (unit_noise.empty() ? normal(random) : noise * unit_noise[node * n + k]);
          const double u[3] = {0.02 + w * e[0], 0, w * e[1]};
          for (int a = 0; a < 3; ++a)
            fields.class_volume_flux[3 * (node * n + k) + a] =
                fields.class_volume_fraction[node * n + k] * u[a];
        }
    return fields;
  }

  /// Twenty fits, each to ten snapshots and their mean (which sums the
  /// extensive fields as coupling::TimeAverage does): every one within 10 %
  /// of S0, and the 95 % intervals holding S0 about 19 times in 20 (at least
  /// 16: the chance of fewer is below 2e-3).
  void expect_recovered(const std::vector<double> &diameters, SegregationClosure closure,
                        const char *name)
  {
    const double s0 = 2.6e-6;
    const std::array<double, 2> e{{std::sin(0.3), std::cos(0.3)}};
    int covered = 0;
    double worst = 0;
    for (std::uint64_t fit_number = 0; fit_number < 20; ++fit_number)
      {
        std::vector<CoarseGrainedFields> snapshots;
        for (std::uint64_t seed = 10 * fit_number; seed < 10 * fit_number + 10; ++seed)
          snapshots.push_back(synthetic_fields(diameters, closure, s0, e, seed));
        CoarseGrainedFields average = snapshots[0];
        for (std::size_t a = 0; a < average.class_volume_flux.size(); ++a)
          {
            average.class_volume_flux[a] = 0;
            for (const auto &snapshot : snapshots)
              average.class_volume_flux[a] += snapshot.class_volume_flux[a] / snapshots.size();
          }
        const auto fit = coupling::fit_segregation_length(average, snapshots, diameters, closure, e,
                                                          no_diffusion);
        if (fit_number == 0)
          std::cout << name << ": S = " << fit.slope << " m (95 % " << fit.low << " to " << fit.high
                    << ") from " << fit.points << " points, S0 = " << s0 << " m\n";
        worst = std::max(worst, std::abs(fit.slope / s0 - 1));
        covered += fit.low < s0 && s0 < fit.high;
        EXPECT_EQ(fit.replicas.size(), snapshots.size());
        // Only the layer counts: 10 of the 20 rows, every class.
        EXPECT_EQ(fit.points, 40u * 10 * diameters.size()) << name;
      }
    std::cout << name << ": largest error of 20 fits " << 100 * worst << " %, S0 within " << covered
              << " of the 20 intervals\n";
    EXPECT_LT(worst, 0.10) << name;
    EXPECT_GE(covered, 16) << name;
  }

  TEST(KinematicFit, RecoversTheSegregationLengthThroughFivePercentNoise)
  {
    expect_recovered({10e-6, 20e-6, 30e-6, 40e-6, 50e-6}, SegregationClosure::polydisperse,
                     "polydisperse, five classes");
    expect_recovered({10e-6, 50e-6}, SegregationClosure::bidisperse, "bidisperse");
  }

  /// A profile far from ln d_k (the middle classes with the smallest, as
  /// the alpha = 5 drum's DEM has them, docs/validation.md), through the same
  /// noise: every sigma_k within 10 % of the largest, in twenty fits, and the
  /// S of the per-class closure within 10 %. Fitted to the polydisperse closure,
  /// the same fields give a profile S ln(d_k / d_first) that misses the
  /// middle classes by far more.
  TEST(KinematicFit, RecoversThePerClassProfileThroughFivePercentNoise)
  {
    const std::vector<double> diameters{10e-6, 20e-6, 30e-6, 40e-6, 50e-6};
    const std::vector<double> profile{0, 1e-6, 1.5e-6, 2e-6, 8e-6};
    const std::array<double, 2> e{{std::sin(0.3), std::cos(0.3)}};
    const double s0 = profile.back() / std::log(5.0);
    double worst = 0, worst_s = 0, polydisperse_miss = 0;
    for (std::uint64_t fit_number = 0; fit_number < 20; ++fit_number)
      {
        std::vector<CoarseGrainedFields> snapshots;
        for (std::uint64_t seed = 10 * fit_number; seed < 10 * fit_number + 10; ++seed)
          snapshots.push_back(
              synthetic_fields(diameters, SegregationClosure::polydisperse, s0, e, seed, profile));
        const auto fit =
            coupling::fit_class_profile(snapshots[0], snapshots, diameters, e, no_diffusion);
        ASSERT_EQ(fit.lengths.size(), 5u);
        EXPECT_EQ(fit.lengths[0].slope, 0);
        for (std::size_t k = 1; k < 5; ++k)
          {
            worst = std::max(worst, std::abs(fit.lengths[k].slope - profile[k]) / profile.back());
            EXPECT_LE(fit.lengths[k].low, fit.lengths[k].high);
          }
        worst_s = std::max(worst_s, std::abs(fit.segregation_length.slope / s0 - 1));
        const double s =
            coupling::fit_segregation_length(snapshots[0], snapshots, diameters,
                                             SegregationClosure::polydisperse, e, no_diffusion)
                .slope;
        polydisperse_miss =
            std::max(polydisperse_miss, std::abs(s * std::log(3.0) - profile[2]) / profile.back());
      }
    std::cout << "per-class profile: largest error " << 100 * worst
              << " % of the span, S of the per-class closure " << 100 * worst_s
              << " %; the polydisperse closure's profile misses the middle class by "
              << 100 * polydisperse_miss << " %\n";
    EXPECT_LT(worst, 0.10);
    EXPECT_LT(worst_s, 0.10);
    EXPECT_GT(polydisperse_miss, 0.2);
  }

  /// Snapshots whose noise is correlated in time, an AR(1) sequence with
  /// correlation 0.6 from one snapshot to the next (the integrated
  /// correlation time (1 + 0.6) / (1 - 0.6) = 4 snapshots): 200 fits of 36
  /// snapshots each, five classes. A 95 % interval must hold S0 in at least
  /// 90 % of them (three standard deviations of the count below 95 %);
  /// the interval of independent snapshots, computed here from the same
  /// replicas, would not.
  TEST(KinematicFit, IntervalsHoldSThroughNoiseCorrelatedInTime)
  {
    const std::vector<double> diameters{10e-6, 20e-6, 30e-6, 40e-6, 50e-6};
    const std::array<double, 2> e{{std::sin(0.3), std::cos(0.3)}};
    const double s0 = 2.6e-6, rho = 0.6;
    const std::size_t values = 40 * 20 * diameters.size(), n_snapshots = 36, n_fits = 200;
    std::mt19937_64 random(7);
    std::normal_distribution<double> normal(0, 1);
    std::size_t covered = 0, covered_if_independent = 0;
    for (std::size_t fit_number = 0; fit_number < n_fits; ++fit_number)
      {
        std::vector<double> noise(values);
        for (double &x : noise)
          x = normal(random);
        std::vector<CoarseGrainedFields> snapshots;
        for (std::size_t t = 0; t < n_snapshots; ++t)
          {
            if (t > 0)
              for (double &x : noise)
                x = rho * x + std::sqrt(1 - rho * rho) * normal(random);
            snapshots.push_back(
                synthetic_fields(diameters, SegregationClosure::polydisperse, s0, e, 0, {}, noise));
          }
        CoarseGrainedFields average = snapshots[0];
        for (std::size_t a = 0; a < average.class_volume_flux.size(); ++a)
          {
            average.class_volume_flux[a] = 0;
            for (const auto &snapshot : snapshots)
              average.class_volume_flux[a] += snapshot.class_volume_flux[a] / n_snapshots;
          }
        const auto fit = coupling::fit_segregation_length(
            average, snapshots, diameters, SegregationClosure::polydisperse, e, no_diffusion);
        covered += fit.low < s0 && s0 < fit.high;
        double mean = 0, variance = 0;
        for (const double r : fit.replicas)
          mean += r / n_snapshots;
        for (const double r : fit.replicas)
          variance += (r - mean) * (r - mean) / (n_snapshots - 1);
        const double half =
            coupling::student_t_95(n_snapshots - 1) * std::sqrt(variance / n_snapshots);
        covered_if_independent += std::abs(fit.slope - s0) < half;
      }
    std::cout << "noise correlated in time (0.6): S0 within " << covered << " of " << n_fits
              << " intervals; " << covered_if_independent
              << " with the interval of independent snapshots\n";
    EXPECT_GE(covered, 180u);
    EXPECT_LT(covered_if_independent, 180u);
  }

  TEST(KinematicFit, StudentQuantiles)
  {
    EXPECT_NEAR(coupling::student_t_95(1), 12.706, 1e-3);
    EXPECT_NEAR(coupling::student_t_95(11), 2.200985, 2e-4 * 2.2);
    EXPECT_NEAR(coupling::student_t_95(30), 2.042272, 2e-4 * 2.04);
    EXPECT_NEAR(coupling::student_t_95(1000), 1.962339, 1e-4);
  }

  TEST(KinematicFit, FieldsWithoutClassVelocitiesAreRefused)
  {
    auto fields = synthetic_fields({1e-5, 2e-5}, SegregationClosure::polydisperse, 1e-6, {0, 1}, 1);
    fields.class_volume_flux.clear();
    EXPECT_THROW(coupling::fit_segregation_length(fields, {}, {1e-5, 2e-5},
                                                  SegregationClosure::polydisperse, {0, 1},
                                                  no_diffusion),
                 std::runtime_error);
  }
} // namespace
