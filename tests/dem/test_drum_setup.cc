#include <base/input_error.h>
#include <dem/drum_setup.h>
#include <dem/lammps_data.h>
#include <dem/neighbor_search.h>
#include <dem/stability.h>

#include <tests/support/input_error.h>
#include <tests/support/scratch_files.h>

#include <gtest/gtest.h>

#include <cmath>
#include <random>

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
               base::InputError);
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
  EXPECT_THROW(dem::check_time_step(limits, 1e-7, false, false), base::InputError);
  EXPECT_EQ(dem::check_time_step(limits, 1e-7, false, true).size(), 3u);
  EXPECT_TRUE(dem::check_time_step(limits, 0.5e-7, false, false).empty());
  dem::ContactParameters explicit_ = seed;
  explicit_.dashpot_integration = dem::DashpotIntegration::explicit_update;
  EXPECT_THROW(
      dem::check_time_step(dem::time_step_limits(explicit_, 10e-6, 3500), 1e-7, false, true),
      base::InputError);
  EXPECT_THROW(dem::check_time_step(limits, 2e-7, false, true), base::InputError);
  // Both pair springs and all four clusters.
  EXPECT_EQ(dem::check_time_step(limits, 2e-7, true, false).size(), 6u);

  // The seed's dt resolves the smallest pair's contact, pi sqrt(m*/k_n), in
  // 3 steps and the smallest particle's on a wall in 4.2.
  const auto resolution = dem::steps_per_smallest_contact(seed, 10e-6, 3500, 1e-7);
  EXPECT_NEAR(resolution.pair, M_PI * std::sqrt(0.5 * 3500 * M_PI / 6 * 1e-15 / 100) / 1e-7, 1e-9);
  EXPECT_NEAR(resolution.wall / resolution.pair, std::sqrt(2.0), 1e-12);
}

namespace
{
  /// The seed's discrete alpha = 5 sample of @p n particles, five classes.
  dem::SampleSizes five_classes(std::int64_t n)
  {
    dem::SampleParameters sample;
    sample.n_particles = n;
    std::mt19937_64 random(1);
    return dem::sample_sizes(sample, random);
  }

  /// A data file of one particle of each of five classes, spaced along x near the bottom of a 1 mm
  /// drum, each moving.
  dem::LammpsData five_atoms()
  {
    dem::LammpsData data;
    data.n_types = 5;
    for (int k = 0; k < 5; ++k)
      {
        const double d = 10e-6 * (k + 1);
        data.add(k + 1, k + 1, d, 3500, dem::Vector(-2e-4 + 1e-4 * k, 0, -4e-4 + 0.5 * d));
        data.particles.velocity.back() = dem::Vector(1e-3 * k, 0, 0);
        data.particles.angular_velocity.back() = dem::Vector(0, 10.0 * k, 0);
      }
    data.box_high = dem::Vector(6e-4, 6e-4, 6e-4);
    data.box_low = -data.box_high;
    return data;
  }

  /// The drum of these tests: exact cylinder of radius 0.5 mm, length 0.4 mm.
  dem::Walls drum_of_radius_half_a_millimetre()
  {
    dem::DrumGeometry geometry{1e-3, 4e-4, 1, 2 * M_PI};
    dem::SimulationParameters simulation;
    simulation.wall_model = dem::WallModel::analytic;
    return dem::drum_walls(geometry, simulation);
  }

  /// The error start_state_particles gives for @p data written to a file,
  /// with @p n particles expected; "" if it takes them.
  std::string refusal_of(const dem::LammpsData &data, std::int64_t n = 5)
  {
    const auto file = testing_support::fresh_directory("start_state") / "start.data";
    dem::write_lammps_data(file, data);
    return testing_support::input_error_of([&] {
      dem::start_state_particles(file, five_classes(n), drum_of_radius_half_a_millimetre(), 0, 3500,
                                 1e-6);
    });
  }
} // namespace

TEST(StartState, TakesEveryAtomInItsClassWithItsVelocitySpinAndTheCasesMass)
{
  const dem::LammpsData data = five_atoms();
  const auto file = testing_support::fresh_directory("start_state_good") / "start.data";
  dem::write_lammps_data(file, data);
  const dem::ParticleSet particles = dem::start_state_particles(
      file, five_classes(5), drum_of_radius_half_a_millimetre(), 0, 3500, 1e-6);
  ASSERT_EQ(particles.size(), 5u);
  for (std::size_t i = 0; i < 5; ++i)
    {
      // Sorted by cells: find the file's atom by its diameter, one per class.
      const int k = particles.size_class[i];
      const double d = 10e-6 * (k + 1);
      EXPECT_NEAR(2 * particles.radius[i], d, 1e-18);
      EXPECT_EQ(particles.position[i], data.particles.position[k]);
      EXPECT_EQ(particles.velocity[i], data.particles.velocity[k]);
      EXPECT_EQ(particles.angular_velocity[i], data.particles.angular_velocity[k]);
      EXPECT_NEAR(particles.mass[i], 3500 * M_PI / 6 * d * d * d, 1e-15 * particles.mass[i]);
    }
}

TEST(StartState, RefusesWhatTheCaseCannotTakeNamingTheFilesLine)
{
  // write_lammps_data's header takes 11 lines (title, blank, atoms, types,
  // blank, three of the box, blank, "Atoms # granular", blank): atom k + 1
  // is on line 12 + k.
  EXPECT_EQ(refusal_of(five_atoms()), "");
  auto expect_refusal = [](const dem::LammpsData &data, const std::vector<std::string> &parts,
                           std::int64_t n = 5) {
    const std::string message = refusal_of(data, n);
    EXPECT_FALSE(message.empty());
    for (const auto &part : parts)
      EXPECT_NE(message.find(part), std::string::npos) << "'" << part << "' not in: " << message;
  };
  expect_refusal(five_atoms(), {"holds 5 particles", "Sample/Number of particles is 6"}, 6);

  dem::LammpsData outside = five_atoms();
  outside.particles.position[2].x() = 4.9e-4;
  expect_refusal(outside, {"start.data:14: atom 3", "beyond the case's drum"});

  dem::LammpsData through_a_lateral_wall = five_atoms();
  through_a_lateral_wall.particles.position[1].y() = 1.95e-4;
  expect_refusal(through_a_lateral_wall, {"start.data:13: atom 2", "lateral walls"});

  dem::LammpsData other_size = five_atoms();
  other_size.particles.radius[3] = 0.5 * 35e-6;
  expect_refusal(other_size, {"start.data:15: atom 4", "3.5e-05 m is not among"});

  dem::LammpsData six_types = five_atoms();
  six_types.n_types = 6;
  six_types.particles.size_class[4] = 5;
  expect_refusal(six_types, {"start.data:16: atom 5", "atom type 6", "5 size classes"});

  dem::LammpsData swapped_type = five_atoms();
  swapped_type.particles.size_class[0] = 1;
  expect_refusal(swapped_type, {"start.data:12: atom 1", "atom type 2", "size class 1"});

  dem::LammpsData denser = five_atoms();
  denser.density[0] = 2500;
  expect_refusal(denser, {"start.data:12: atom 1", "DEM/Density"});
}
