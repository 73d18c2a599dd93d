// The seed's observables on beds built to have known answers: a bed with a
// plane surface at a set angle in solid-body rotation (slope, active and
// passive shares, axial zones), and fully segregated against randomly mixed
// beds (Lacey's index, Danckwerts' intensity, the radial segregation index).

#include <dem/drum_observables.h>

#include <gtest/gtest.h>

#include <cmath>
#include <random>

namespace
{
  constexpr double d = 10e-6;
  constexpr double density = 3500;
  constexpr double drum_radius = 40 * d;
  constexpr double drum_length = 20 * d;
  constexpr double omega = 30;

  dem::DrumGeometry geometry()
  {
    return {2 * drum_radius, drum_length, omega, 2 * M_PI / omega};
  }

  /// Two classes, d and 1.5 d: small below 1.25 d, large above.
  dem::SizeClasses two_classes()
  {
    return {{d, 1.5 * d}, {0.5, 0.5}, {0, 0}, {d, 1.5 * d}};
  }

  /// Lattice sites (spacing 0.999 d, so that neighbours touch) inside the
  /// drum and below the line z = intercept + slope x.
  std::vector<dem::Vector> bed_sites(double slope, double intercept)
  {
    std::vector<dem::Vector> sites;
    const double spacing = 0.999 * d;
    const int n = static_cast<int>(drum_radius / spacing);
    for (int i = -n; i <= n; ++i)
      for (int j = -n; j <= n; ++j)
        for (double y = -0.5 * drum_length + 0.5 * spacing; y < 0.5 * drum_length; y += spacing)
          {
            const dem::Vector x(i * spacing, y, j * spacing);
            if (std::hypot(x.x(), x.z()) < drum_radius - d && x.z() < intercept + slope * x.x())
              sites.push_back(x);
          }
    return sites;
  }

  dem::SimulationSettings settings()
  {
    dem::SimulationSettings settings;
    settings.time_step = 1e-12;
    settings.contact.normal_stiffness = 100;
    settings.contact.tangential_stiffness = 80;
    settings.contact.normal_damping = 0;
    settings.contact.tangential_damping = 0;
    settings.contact.dashpot_integration = dem::DashpotIntegration::explicit_update;
    settings.gravity = dem::Vector::Zero();
    settings.skin = 0.3 * d;
    return settings;
  }

  dem::ObservableParameters parameters()
  {
    dem::ObservableParameters parameters;
    parameters.averaging_start = 0;
    return parameters;
  }
} // namespace

TEST(DrumObservables, PlaneSurfaceInSolidBodyRotationGivesItsAngleAndNoActiveParticle)
{
  for (const double beta : {20.0, 35.0})
    for (const double sense : {1.0, -1.0})
      {
        const double slope = -std::tan(beta * M_PI / 180);
        dem::ParticleSet particles;
        for (const dem::Vector &x : bed_sites(slope, -10 * d))
          {
            particles.add(x, 0.5 * d, density);
            // The drum's rotation (sense 1), or against it (-1): all down-slope.
            particles.velocity.back() = sense * dem::Vector(omega * x.z(), 0, -omega * x.x());
          }
        const std::size_t n = particles.size();
        dem::Simulation simulation(std::move(particles), dem::Walls{}, settings());
        simulation.step(); // the contacts of the touching lattice

        dem::DrumObservables observables(geometry(), two_classes(), parameters(), 1);
        observables.begin_turning(simulation.particles());
        const dem::ObservableRow row = observables.sample(simulation, 1);
        // The surface's columns are d wide and step by d: within 2 degrees.
        EXPECT_NEAR(row.beta_from_horizontal, beta, 2.0) << n << " particles";
        EXPECT_NEAR(row.beta_from_vertical, 90 - beta, 2.0);
        EXPECT_LT(row.surface_rms_deviation, 0.5);
        EXPECT_DOUBLE_EQ(row.active_share, sense > 0 ? 0.0 : 1.0);
        EXPECT_DOUBLE_EQ(row.active_share + row.passive_share, 1.0);
        // Twenty layers along y: four in each of the five slabs.
        EXPECT_NEAR(row.axial_share[0], 0.2, 1e-12);
        EXPECT_NEAR(row.axial_share[1], 0.2, 1e-12);
        EXPECT_NEAR(row.axial_share[2], 0.2, 1e-12);
        // Zone D holds half of the bed at the start.
        EXPECT_NEAR(row.radial_share, 0.5, 0.02);
      }
}

TEST(DrumObservables, MixingIndicesTellSegregatedFromRandomlyMixedBeds)
{
  std::mt19937_64 random(7);
  auto sampled = [&](auto &&is_small) {
    dem::ParticleSet particles;
    // One draw per site: its radius and its class from the same answer.
    for (const dem::Vector &x : bed_sites(0, 5 * d))
      {
        const bool small = is_small(x);
        particles.add(x, small ? 0.5 * d : 0.75 * d, density, small ? 0 : 1);
      }
    // No step: the indices read positions and sizes only.
    dem::Simulation simulation(std::move(particles), dem::Walls{}, settings());
    dem::DrumObservables observables(geometry(), two_classes(), parameters(), 1);
    observables.begin_turning(simulation.particles());
    const dem::ObservableRow row = observables.sample(simulation, 1);
    // The cells used hold at least half of what a cell inside the lattice holds.
    const double full_cell = std::pow(observables.mixing_cell_size() / (0.999 * d), 3);
    EXPECT_GE(row.mixing_cell_particles, 0.5 * full_cell);
    EXPECT_LE(row.mixing_cell_particles, 1.1 * full_cell);
    return row;
  };

  // Small particles on the left, large on the right.
  const dem::ObservableRow halves = sampled([](const dem::Vector &x) { return x.x() < 0; });
  // Only the cells across the middle hold both kinds.
  EXPECT_LT(halves.lacey_index, 0.15);
  EXPECT_GT(halves.danckwerts_intensity, 0.85);

  // Small particles in the core around the centroid, large outside.
  double cx = 0, cz = 0;
  const auto sites = bed_sites(0, 5 * d);
  for (const auto &x : sites)
    {
      cx += x.x() / sites.size();
      cz += x.z() / sites.size();
    }
  const dem::ObservableRow core =
      sampled([&](const dem::Vector &x) { return std::hypot(x.x() - cx, x.z() - cz) < 15 * d; });
  EXPECT_GT(core.radial_segregation_index, 0.3);

  // Each site small or large at random, with equal volumes of both.
  std::vector<bool> small_site;
  std::size_t site = 0;
  std::bernoulli_distribution small_draw(1.5 * 1.5 * 1.5 / (1 + 1.5 * 1.5 * 1.5));
  for (std::size_t k = 0; k < sites.size(); ++k)
    small_site.push_back(small_draw(random));
  const dem::ObservableRow mixed =
      sampled([&](const dem::Vector &) { return small_site[site++ % small_site.size()]; });
  // Lacey's index of a random mixture is 1 by construction of its
  // reference variance (Poole et al. for two particle volumes).
  EXPECT_NEAR(mixed.lacey_index, 1.0, 0.05);
  // Its intensity is the random mixture's own, about 1/n for cells of
  // n = 27 sites of two volumes (0.055).
  EXPECT_LT(mixed.danckwerts_intensity, 0.1);
  EXPECT_NEAR(mixed.radial_segregation_index, 0.0, 0.05);
}
