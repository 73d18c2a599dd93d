#include <dem/drum_setup.h>
#include <dem/input_error.h>
#include <dem/neighbor_search.h>
#include <dem/stability.h>

#include <gtest/gtest.h>

#include <cmath>

TEST(DrumSetup, DiscreteClassesHoldEqualVolumesAndExactlyNParticles)
{
  dem::SampleParameters sample;
  sample.n_particles = 10007;
  const dem::SizeClasses classes = dem::discrete_size_classes(sample);
  ASSERT_EQ(classes.diameter.size(), 5u);
  EXPECT_DOUBLE_EQ(classes.diameter.front(), 10e-6);
  EXPECT_DOUBLE_EQ(classes.diameter.back(), 50e-6);
  std::int64_t total = 0;
  for (std::size_t k = 0; k < 5; ++k)
    {
      total += classes.count[k];
      // n_k d_k^3 is the same for every class (equal volume), up to rounding of n_k.
      const double volume_ratio = classes.number_fraction[k] * std::pow(classes.diameter[k], 3) /
                                  (classes.number_fraction[0] * std::pow(classes.diameter[0], 3));
      EXPECT_NEAR(volume_ratio, 1.0, 1e-12);
      EXPECT_NEAR(classes.count[k], classes.number_fraction[k] * sample.n_particles, 1.0);
    }
  EXPECT_EQ(total, sample.n_particles);
}

TEST(DrumSetup, DrumSizeFollowsFromTheFillingAndOmegaFromFroude)
{
  dem::SampleParameters sample;
  dem::DrumParameters drum;
  const auto classes = dem::discrete_size_classes(sample);
  const dem::DrumGeometry geometry = dem::drum_geometry(sample, drum);
  double solid = 0;
  for (std::size_t k = 0; k < 5; ++k)
    solid += classes.count[k] * M_PI / 6 * std::pow(classes.diameter[k], 3);
  const double drum_volume = M_PI / 4 * geometry.diameter * geometry.diameter * geometry.length;
  EXPECT_NEAR(solid / 0.6 / drum_volume, 0.2, 1e-12);
  EXPECT_NEAR(geometry.length / geometry.diameter, 0.4, 1e-12);
  EXPECT_NEAR(geometry.angular_velocity * geometry.angular_velocity * geometry.diameter / 9.81,
              0.25, 1e-12);
  // The seed reports 1800 um at alpha = 5 and N_p = 50,000; the 2L it does not give sets ours.
  EXPECT_GT(geometry.diameter, 1.0e-3);
  EXPECT_LT(geometry.diameter, 2.0e-3);
}

TEST(DrumSetup, FillPlacesEveryParticleInsideWithoutOverlapAndMixed)
{
  dem::SampleParameters sample;
  sample.n_particles = 2000;
  dem::DrumParameters drum;
  const auto classes = dem::discrete_size_classes(sample);
  const auto geometry = dem::drum_geometry(sample, drum);
  std::mt19937_64 random(1);
  const dem::ParticleSet particles = dem::fill_drum(dem::sample_sizes(sample, random), geometry,
                                                    0.5 * geometry.diameter, 3500, random);
  ASSERT_EQ(particles.size(), 2000u);
  for (std::size_t i = 0; i < particles.size(); ++i)
    {
      const dem::Vector &x = particles.position[i];
      EXPECT_LT(std::hypot(x.x(), x.z()) + particles.radius[i], 0.5 * geometry.diameter);
      EXPECT_LT(std::abs(x.y()) + particles.radius[i], 0.5 * geometry.length);
    }
  EXPECT_TRUE(dem::find_pairs_within(particles.position, particles.radius, 0.0).empty());

  // Mixed: the smallest and the largest class sit at about the same mean height.
  double height[2] = {0, 0}, count[2] = {0, 0};
  for (std::size_t i = 0; i < particles.size(); ++i)
    if (particles.size_class[i] == 0 || particles.size_class[i] == 4)
      {
        const int c = particles.size_class[i] == 0 ? 0 : 1;
        height[c] += particles.position[i].z();
        ++count[c];
      }
  EXPECT_NEAR(height[0] / count[0], height[1] / count[1], 0.15 * geometry.diameter);

  sample.n_particles = 20000; // into the drum of 2,000
  EXPECT_THROW(dem::fill_drum(dem::sample_sizes(sample, random), geometry, 0.5 * geometry.diameter,
                              3500, random),
               dem::InputError);
}

TEST(DrumSetup, GeneratedSampleFollowsTheSeedsEquationFour)
{
  // The seed's Fig. 2: the cumulative volume fraction of a sample of eq. 4's
  // P(d) ~ d^-3 rises linearly in d (continuous form); the discrete form puts
  // the same volume in each class, (k + 1) / n up to class k. The counts are
  // whole numbers, at most one particle from N P_k each, so the sample's
  // cumulative volume may miss (k + 1) / n by at most sum_j d_j^3 / V (the
  // numerator and the total volume V both off by under one particle a class).
  for (const double alpha : {2.0, 5.0})
    {
      dem::SampleParameters sample;
      sample.n_particles = 20011;
      sample.size_ratio = alpha;
      dem::DrumParameters drum;
      const auto classes = dem::discrete_size_classes(sample);
      const auto geometry = dem::drum_geometry(sample, drum);
      std::mt19937_64 random(3);
      const dem::ParticleSet particles = dem::fill_drum(dem::sample_sizes(sample, random), geometry,
                                                        0.5 * geometry.diameter, 3500, random);
      const auto rows = dem::sample_distribution(classes, particles);
      ASSERT_EQ(rows.size(), 5u);

      double total_volume = 0;
      for (std::size_t i = 0; i < particles.size(); ++i)
        total_volume += std::pow(2 * particles.radius[i], 3);
      double p_sum = 0, rounding_bound = 0;
      for (double d : classes.diameter)
        {
          p_sum += std::pow(d, -3);
          rounding_bound += std::pow(d, 3) / total_volume;
        }
      for (std::size_t k = 0; k < rows.size(); ++k)
        {
          const double d = rows[k].diameter;
          EXPECT_DOUBLE_EQ(d, 10e-6 * (1 + (alpha - 1) * k / 4.0)) << "alpha " << alpha;
          EXPECT_NEAR(rows[k].number_fraction_eq4, std::pow(d, -3) / p_sum, 1e-15);
          EXPECT_NEAR(rows[k].count, sample.n_particles * rows[k].number_fraction_eq4, 1.0);
          EXPECT_NEAR(rows[k].cumulative_volume_fraction, (k + 1) / 5.0, rounding_bound)
              << "alpha " << alpha << ", class " << k;
          EXPECT_DOUBLE_EQ(rows[k].cumulative_volume_fraction_continuous, k / 4.0);
        }
      EXPECT_DOUBLE_EQ(rows.back().cumulative_volume_fraction, 1.0);
    }
}

TEST(DrumSetup, ContinuousSampleFollowsTheSeedsEquationFour)
{
  // Diameters drawn from P(d) ~ d^-3 and binned into five classes of equal
  // width: each class's count is binomial about N_p times eq. 4's integral
  // over it (within 4 standard deviations), and each class holds a fifth of
  // the volume (eq. 4 puts equal volume in equal widths of d), within the
  // sampling noise of the volume (1 % at N_p = 50,000).
  for (const double alpha : {2.0, 5.0})
    {
      dem::SampleParameters sample;
      sample.n_particles = 50000;
      sample.size_ratio = alpha;
      sample.size_distribution = dem::SizeDistribution::continuous;
      std::mt19937_64 random(11);
      const dem::SampleSizes sizes = dem::sample_sizes(sample, random);
      const dem::SizeClasses &classes = sizes.classes;
      ASSERT_EQ(classes.diameter.size(), 5u);
      EXPECT_DOUBLE_EQ(classes.lower_edge.front(), 10e-6);
      EXPECT_DOUBLE_EQ(classes.diameter.back(), alpha * 10e-6);

      double total_volume = 0, fraction_sum = 0;
      std::vector<double> class_volume;
      for (std::size_t k = 0; k < 5; ++k)
        {
          const double p = classes.number_fraction[k];
          fraction_sum += p;
          EXPECT_NEAR(classes.count[k], sample.n_particles * p,
                      4 * std::sqrt(sample.n_particles * p * (1 - p)))
              << "alpha " << alpha << ", class " << k;
          ASSERT_EQ(sizes.diameters[k].size(), std::size_t(classes.count[k]));
          double volume = 0;
          for (const double d : sizes.diameters[k])
            {
              EXPECT_GE(d, classes.lower_edge[k]);
              EXPECT_LE(d, classes.diameter[k]);
              volume += d * d * d;
            }
          class_volume.push_back(volume);
          total_volume += volume;
        }
      EXPECT_NEAR(fraction_sum, 1.0, 1e-12);
      for (std::size_t k = 0; k < 5; ++k)
        EXPECT_NEAR(class_volume[k] / total_volume, 0.2, 0.01) << "alpha " << alpha;
      // The drum is sized by this sample's form: the drawn volume fills it
      // at the set degree (within the 1 % noise of the volume), and the
      // fill places every particle without overlap.
      dem::DrumParameters drum;
      const auto geometry = dem::drum_geometry(sample, drum);
      const double bed = M_PI / 6 * total_volume / 0.6;
      EXPECT_NEAR(bed / (M_PI / 4 * std::pow(geometry.diameter, 2) * geometry.length), 0.2, 0.002);
      sample.n_particles = 1000;
      const dem::ParticleSet particles = dem::fill_drum(dem::sample_sizes(sample, random), geometry,
                                                        0.5 * geometry.diameter, 3500, random);
      EXPECT_EQ(particles.size(), 1000u);
      EXPECT_TRUE(dem::find_pairs_within(particles.position, particles.radius, 0.0).empty());
      sample.n_particles = 50000;

      // A number fraction by eq. 4's closed form: the smallest class.
      const double d1 = 10e-6 * (1 + (alpha - 1) / 5);
      EXPECT_NEAR(classes.number_fraction[0],
                  (1 - std::pow(10e-6 / d1, 2)) / (1 - std::pow(alpha, -2)), 1e-12);
    }
}

TEST(Stability, LimitsOfThePhysicsNotesForTheSeedsSmallestPair)
{
  const dem::ContactParameters seed;
  const auto limits = dem::time_step_limits(seed, 10e-6, 3500);
  auto value = [&](const std::string &name) {
    for (const auto &limit : limits)
      if (limit.name == name)
        return limit.value;
    return -1.0;
  };
  EXPECT_NEAR(value("normal_spring_pair"), 1.91e-7, 0.01e-7);
  EXPECT_NEAR(value("tangential_spring_pair"), 1.14e-7, 0.01e-7);
  EXPECT_NEAR(value("normal_spring_cluster_6"), 1.35e-7, 0.01e-7);
  EXPECT_NEAR(value("normal_spring_cluster_12"), 0.96e-7, 0.01e-7);
  EXPECT_NEAR(value("tangential_spring_cluster_6"), 0.81e-7, 0.01e-7);
  EXPECT_NEAR(value("tangential_spring_cluster_12"), 0.57e-7, 0.01e-7);
  EXPECT_NEAR(value("normal_dashpot_pair"), 3.67e-8, 0.01e-8);
  EXPECT_NEAR(value("tangential_dashpot_pair"), 1.05e-8, 0.01e-8);

  // The seed's dt is beyond three cluster limits (normal with 12 contacts,
  // tangential with 6 and 12): refused unless they are accepted, then warned;
  // refused with explicit dashpots whatever the clusters.
  EXPECT_THROW(dem::check_time_step(limits, 1e-7, false, false), dem::InputError);
  EXPECT_EQ(dem::check_time_step(limits, 1e-7, false, true).size(), 3u);
  EXPECT_TRUE(dem::check_time_step(limits, 0.5e-7, false, false).empty());
  dem::ContactParameters explicit_ = seed;
  explicit_.dashpot_integration = dem::DashpotIntegration::explicit_update;
  EXPECT_THROW(
      dem::check_time_step(dem::time_step_limits(explicit_, 10e-6, 3500), 1e-7, false, true),
      dem::InputError);
  EXPECT_THROW(dem::check_time_step(limits, 2e-7, false, true), dem::InputError);
  // Both pair springs and all four clusters.
  EXPECT_EQ(dem::check_time_step(limits, 2e-7, true, false).size(), 6u);

  // The seed's dt resolves the smallest pair's contact, pi sqrt(m*/k_n), in
  // 3 steps and the smallest particle's on a wall in 4.2.
  const auto resolution = dem::steps_per_smallest_contact(seed, 10e-6, 3500, 1e-7);
  EXPECT_NEAR(resolution.pair, M_PI * std::sqrt(0.5 * 3500 * M_PI / 6 * 1e-15 / 100) / 1e-7, 1e-9);
  EXPECT_NEAR(resolution.wall / resolution.pair, std::sqrt(2.0), 1e-12);
}
