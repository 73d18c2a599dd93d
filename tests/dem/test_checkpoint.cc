// A checkpointed Simulation continues bit for bit.

#include <dem/drum_run.h>
#include <dem/drum_setup.h>
#include <dem/simulation.h>

#include <gtest/gtest.h>

#include <filesystem>

#include <omp.h>

namespace
{
  /// A turning drum of 400 particles at alpha = 5 with the ci preset's
  /// contact law, the mesh wall, and the seed's implicit dashpots.
  dem::Simulation turning_drum(std::int64_t n_particles = 400,
                               dem::AxialBoundary axial = dem::AxialBoundary::walls)
  {
    dem::SampleParameters sample;
    sample.n_particles = n_particles;
    dem::DrumParameters drum;
    dem::SimulationParameters simulation;
    simulation.time_step = 4e-7;
    simulation.contact.normal_stiffness = 1;
    simulation.contact.tangential_stiffness = 0.8;
    simulation.contact.normal_damping = 5e-6;
    simulation.contact.tangential_damping = 5e-6;
    simulation.axial_boundary = axial;
    auto geometry = dem::drum_geometry(sample, drum);
    dem::Walls walls = dem::drum_walls(geometry, simulation);
    walls.angular_velocity = geometry.angular_velocity;
    std::mt19937_64 random(7);
    dem::ParticleSet particles = dem::fill_drum(dem::sample_sizes(sample, random), geometry,
                                                dem::wall_inner_radius(walls), 3500, random);
    dem::SimulationSettings settings;
    settings.time_step = simulation.time_step;
    settings.contact = simulation.contact;
    settings.skin = 3e-6;
    if (axial == dem::AxialBoundary::periodic)
      settings.axial_period = geometry.length;
    return dem::Simulation(std::move(particles), std::move(walls), settings);
  }

  void expect_identical(const dem::Simulation &a, const dem::Simulation &b)
  {
    ASSERT_EQ(a.step_count(), b.step_count());
    EXPECT_EQ(a.time(), b.time());
    EXPECT_EQ(a.walls().angle(), b.walls().angle());
    EXPECT_EQ(a.n_neighbor_rebuilds(), b.n_neighbor_rebuilds());
    const auto &p = a.particles(), &q = b.particles();
    for (std::size_t i = 0; i < p.size(); ++i)
      {
        ASSERT_EQ(p.position[i], q.position[i]) << "particle " << i;
        ASSERT_EQ(p.velocity[i], q.velocity[i]) << "particle " << i;
        ASSERT_EQ(p.angular_velocity[i], q.angular_velocity[i]) << "particle " << i;
      }
    EXPECT_EQ(a.energy().total(), b.energy().total());
  }
} // namespace

namespace
{
  /// Runs 2 n steps on @p threads_uninterrupted threads with a checkpoint
  /// after n, then resumes that checkpoint on @p threads_resumed threads for
  /// n steps: both must end in the same state, bit for bit.
  void expect_resumed_run_identical(std::int64_t n_particles, int n, int threads_uninterrupted,
                                    int threads_resumed,
                                    dem::AxialBoundary axial = dem::AxialBoundary::walls)
  {
    const auto file = std::filesystem::temp_directory_path() /
                      ("drum_test_checkpoint_" + std::to_string(n_particles) +
                       (axial == dem::AxialBoundary::periodic ? "_periodic" : "") + ".h5");
    omp_set_num_threads(threads_uninterrupted);
    dem::Simulation uninterrupted = turning_drum(n_particles, axial);
    for (int s = 0; s < n; ++s)
      uninterrupted.step();
    {
      base::Hdf5Writer writer(file);
      uninterrupted.write_checkpoint(writer, "dem");
      writer.commit();
    }
    for (int s = 0; s < n; ++s)
      uninterrupted.step();
    ASSERT_GT(uninterrupted.contact_statistics().n_particle_contacts, 0u);
    ASSERT_GT(uninterrupted.n_neighbor_rebuilds(), 2);

    omp_set_num_threads(threads_resumed);
    dem::Simulation resumed = turning_drum(n_particles, axial);
    resumed.read_checkpoint(base::Hdf5Reader(file), "dem");
    for (int s = 0; s < n; ++s)
      resumed.step();
    omp_set_num_threads(1);
    expect_identical(uninterrupted, resumed);
  }
} // namespace

TEST(Checkpoint, NStepsThenRestoreThenNStepsEqualsTwoNStepsBitForBit)
{
  // 3000 steps, 1.2 ms: settling and the first contacts with the turning wall.
  expect_resumed_run_identical(400, 3000, 1, 1);
}

TEST(Checkpoint, AThreadedRunResumedOnTwoThreadsEqualsItsUninterruptedRunOnOne)
{
  // 1,200 particles run on the threads, with the implicit dashpots in their
  // column order, which the resumed run rebuilds from the checkpoint.
  expect_resumed_run_identical(1200, 2000, 1, 2);
}

TEST(Checkpoint, APeriodicThreadedRunResumedOnTwoThreadsEqualsItsUninterruptedRunOnOne)
{
  // The pairs across the periodic ends keep their images through the
  // checkpoint, and their dashpot impulses the column ring's order.
  expect_resumed_run_identical(1200, 2000, 1, 2, dem::AxialBoundary::periodic);
}

TEST(Checkpoint, ACheckpointOfAnotherSceneIsRefused)
{
  const auto file = std::filesystem::temp_directory_path() / "drum_test_checkpoint_other.h5";
  dem::ParticleSet two;
  two.add(dem::Vector::Zero(), 5e-6, 3500);
  two.add(dem::Vector(2e-5, 0, 0), 5e-6, 3500);
  dem::SimulationSettings settings;
  settings.time_step = 1e-8;
  settings.skin = 3e-6;
  const dem::Simulation small(std::move(two), dem::Walls{}, settings);
  {
    base::Hdf5Writer writer(file);
    small.write_checkpoint(writer, "dem");
    writer.commit();
  }
  dem::Simulation drum = turning_drum();
  EXPECT_THROW(drum.read_checkpoint(base::Hdf5Reader(file), "dem"), std::runtime_error);
}

TEST(Threads, OneAndTwoThreadsGiveTheSameBits)
{
  // 1,200 particles: enough for the particle loops to run on the threads.
  // Forces are gathered per particle in pair order, so the sums do not
  // depend on how the pairs are shared out.
  auto run = [](int threads) {
    omp_set_num_threads(threads);
    dem::Simulation simulation = turning_drum(1200);
    for (int s = 0; s < 5000; ++s) // 2 ms: falling, first contacts, the wall turning
      simulation.step();
    return simulation;
  };
  const dem::Simulation one = run(1);
  const dem::Simulation two = run(2);
  omp_set_num_threads(1);
  ASSERT_GT(one.contact_statistics().n_particle_contacts, 0u);
  expect_identical(one, two);
}

// A checkpoint names its run's parameters; one written before a parameter
// existed resumes only where this run leaves that parameter at its default.
TEST(Checkpoint, AParameterAddedSinceTheCheckpointIsAcceptedAtItsDefaultOnly)
{
  const std::string stored = "Drum/Rotations = 5\nSample/Random seed = 1\n";
  const std::string defaults =
      "Drum/Rotations = 20\nSample/Random seed = 1\nSample/Start state = \"\"\n";
  EXPECT_EQ(dem::differing_parameters(stored, stored, defaults), "");
  EXPECT_EQ(dem::differing_parameters(stored, stored + "Sample/Start state = \"\"\n", defaults),
            "");
  EXPECT_EQ(
      dem::differing_parameters(stored, stored + "Sample/Start state = \"bed.data\"\n", defaults),
      "Sample/Start state = none there, \"bed.data\" now");
  EXPECT_EQ(
      dem::differing_parameters(stored, "Drum/Rotations = 6\nSample/Random seed = 1\n", defaults),
      "Drum/Rotations = 5 there, 6 now");
  EXPECT_EQ(dem::differing_parameters(stored, "Drum/Rotations = 5\n", defaults),
            "Sample/Random seed = 1 there, none now");
}
