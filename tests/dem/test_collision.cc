// Head-on collisions against the restitution of the clipped linear
// spring-dashpot (Schwager & Poeschel 2007), for explicit and implicit dashpots.

#include <dem/simulation.h>

#include <gtest/gtest.h>

#include <cmath>

namespace
{
  constexpr double density = 3500;
  constexpr double stiffness = 100;

  struct Collision
  {
    double restitution;
    bool never_attractive;
    int steps_in_contact;
  };

  /// Two equal spheres of diameter @p diameter approach at @p speed with
  /// damping ratio @p zeta and @p steps_per_contact steps per t_c.
  Collision collide(dem::DashpotIntegration integration, double zeta, double steps_per_contact,
                    double diameter = 10e-6, double speed = 0.05)
  {
    dem::ParticleSet particles;
    const double r = 0.5 * diameter;
    particles.add(dem::Vector(-r - 1e-9, 0, 0), r, density);
    particles.add(dem::Vector(r + 1e-9, 0, 0), r, density);
    particles.velocity[0] = dem::Vector(0.5 * speed, 0, 0);
    particles.velocity[1] = dem::Vector(-0.5 * speed, 0, 0);
    const double reduced_mass = 0.5 * particles.mass[0];

    dem::SimulationSettings settings;
    settings.contact.normal_stiffness = stiffness;
    settings.contact.tangential_stiffness = 0.8 * stiffness;
    settings.contact.normal_damping = 2 * zeta * std::sqrt(reduced_mass * stiffness);
    settings.contact.tangential_damping = settings.contact.normal_damping;
    settings.contact.dashpot_integration = integration;
    settings.gravity = dem::Vector::Zero();
    settings.skin = 0.3 * diameter;
    const double contact_time = M_PI * std::sqrt(reduced_mass / stiffness);
    settings.time_step = contact_time / steps_per_contact;

    dem::Simulation simulation(std::move(particles), dem::Walls{}, settings);
    Collision result{0, true, 0};
    double previous_separation_speed = -speed;
    for (int step = 0; step < 20 * steps_per_contact; ++step)
      {
        simulation.step();
        const auto &v = simulation.particles().velocity;
        const double separation_speed = v[1].x() - v[0].x();
        // A repulsive-only contact can only increase the speed of separation.
        if (separation_speed < previous_separation_speed - 1e-12 * speed)
          result.never_attractive = false;
        previous_separation_speed = separation_speed;
        result.steps_in_contact += simulation.contact_statistics().n_particle_contacts;
      }
    result.restitution = previous_separation_speed / speed;
    return result;
  }
} // namespace

TEST(Restitution, ClosedFormMatchesTheValuesOfThePhysicsNotes)
{
  EXPECT_NEAR(dem::clipped_restitution(0.234), 0.526, 1e-3);
  EXPECT_NEAR(dem::clipped_restitution(2.6), 0.0306, 2e-4);
  EXPECT_NEAR(dem::clipped_restitution(1.0), std::exp(-2.0), 1e-12);
  EXPECT_NEAR(dem::clipped_restitution(1.0 - 1e-9), std::exp(-2.0), 1e-7);
  EXPECT_NEAR(dem::clipped_restitution(1.0 + 1e-9), std::exp(-2.0), 1e-7);
  EXPECT_EQ(dem::clipped_restitution(0.0), 1.0);
  for (double e : {0.03, 0.3, 0.5, 0.9})
    EXPECT_NEAR(dem::clipped_restitution(dem::damping_ratio_for_restitution(e)), e, 1e-12);
}

/// (dashpot integration, zeta, the smallest number of steps per contact time
/// at which the restitution is within 1 %). The implicit update is second
/// order but its error constant is larger for the overdamped pair: 200 steps
/// there, 75 for the explicit one (1.0 % at 50)
/// (docs/dem.md has the table from 3 to 300 steps).
class HeadOnCollision
    : public ::testing::TestWithParam<std::tuple<dem::DashpotIntegration, double, double>>
{
};

TEST_P(HeadOnCollision, RestitutionWithinOnePercent)
{
  const auto [integration, zeta, fewest_steps] = GetParam();
  const double expected = dem::clipped_restitution(zeta);
  for (double steps : {fewest_steps, 2 * fewest_steps})
    {
      const Collision collision = collide(integration, zeta, steps);
      EXPECT_NEAR(collision.restitution, expected, 0.01 * expected)
          << "zeta " << zeta << ", " << steps << " steps per contact";
      EXPECT_TRUE(collision.never_attractive);
      EXPECT_GT(collision.steps_in_contact, 0.1 * steps);
    }
}

INSTANTIATE_TEST_SUITE_P(
    SeedsLargestAndSmallestPair, HeadOnCollision,
    ::testing::Values(std::make_tuple(dem::DashpotIntegration::explicit_update, 0.234, 50.0),
                      std::make_tuple(dem::DashpotIntegration::explicit_update, 2.6, 75.0),
                      std::make_tuple(dem::DashpotIntegration::implicit_update, 0.234, 50.0),
                      std::make_tuple(dem::DashpotIntegration::implicit_update, 2.6, 200.0)));

TEST(HeadOnCollision, ImplicitDashpotStaysBoundedFarBeyondTheExplicitLimit)
{
  // The seed's smallest pair at the seed's dt: gamma dt / m* = 5.4, 2.7 times
  // the explicit limit, 3 steps per contact. The implicit update must stay
  // bounded (a rebound between 0 and 1, never attractive: coarse, not
  // accurate, at 3 steps); the explicit one must be seen to fail.
  const double reduced_mass = 0.5 * density * M_PI / 6 * 1e-15;
  const double zeta = 5e-5 / (2 * std::sqrt(reduced_mass * stiffness));
  const double steps_per_contact = M_PI * std::sqrt(reduced_mass / stiffness) / 1e-7;
  const Collision implicit =
      collide(dem::DashpotIntegration::implicit_update, zeta, steps_per_contact);
  EXPECT_GE(implicit.restitution, 0.0);
  EXPECT_LT(implicit.restitution, 0.5);
  EXPECT_TRUE(implicit.never_attractive);
  const Collision explicit_ =
      collide(dem::DashpotIntegration::explicit_update, zeta, steps_per_contact);
  EXPECT_TRUE(explicit_.restitution > 1 || !explicit_.never_attractive)
      << "explicit restitution " << explicit_.restitution;
}
