// The contact forces the engine reports (Simulation::contacts()), which the
// drum's stress and force observables sum: over a whole collision their
// impulse must be the momentum each particle gained, dashpots included, and a
// sphere at rest on a plane must be carried by exactly its weight.

#include <dem/simulation.h>

#include <gtest/gtest.h>

#include <cmath>

namespace
{
  constexpr double density = 3500;
  constexpr double radius = 5e-6;

  dem::SimulationSettings settings_for(dem::DashpotIntegration integration, double zeta)
  {
    const double mass = density * 4.0 / 3 * M_PI * std::pow(radius, 3);
    dem::SimulationSettings settings;
    settings.contact.normal_stiffness = 100;
    settings.contact.tangential_stiffness = 80;
    settings.contact.normal_damping = 2 * zeta * std::sqrt(0.5 * mass * 100);
    settings.contact.tangential_damping = settings.contact.normal_damping;
    settings.contact.friction_coefficient = 0.5;
    settings.contact.dashpot_integration = integration;
    // 100 steps per contact time of the pair.
    settings.time_step = M_PI * std::sqrt(0.5 * mass / 100) / 100;
    settings.skin = 0.6 * radius;
    return settings;
  }

  class ContactRecords : public ::testing::TestWithParam<dem::DashpotIntegration>
  {
  };
} // namespace

TEST_P(ContactRecords, ImpulseOverACollisionIsTheMomentumGainedDashpotsIncluded)
{
  // An oblique, spinning, over-damped collision (zeta = 2.6, the seed's
  // smallest pair): the dashpots carry most of the impulse, so dropping them
  // from the record would miss it by far more than the tolerance.
  dem::SimulationSettings settings = settings_for(GetParam(), 2.6);
  settings.gravity = dem::Vector::Zero();
  dem::ParticleSet particles;
  particles.add(dem::Vector(-radius - 1e-8, 0, 0), radius, density);
  particles.add(dem::Vector(radius + 1e-8, 0.4 * radius, 0), radius, density);
  particles.velocity[0] = dem::Vector(0.05, 0, 0.01);
  particles.velocity[1] = dem::Vector(-0.05, 0, 0);
  particles.angular_velocity[1] = dem::Vector(0, 0, 2e3);
  dem::Simulation simulation(std::move(particles), dem::Walls{}, settings);
  simulation.record_contact_forces(true);

  const dem::Vector momentum_before =
      simulation.particles().mass[0] * simulation.particles().velocity[0];
  dem::Vector impulse = dem::Vector::Zero();
  int steps_in_contact = 0;
  for (int step = 0; step < 2000; ++step)
    {
      simulation.step();
      for (const auto &contact : simulation.contacts())
        {
          ASSERT_EQ(contact.i, 0u);
          ASSERT_EQ(contact.j, 1);
          // The contact point lies on the line of centres, within the pair.
          const dem::Vector &xi = simulation.particles().position[0];
          const dem::Vector &xj = simulation.particles().position[1];
          EXPECT_LT((contact.point - xi).norm(), radius);
          EXPECT_LT((contact.point - xj).norm(), radius);
          EXPECT_NEAR((contact.point - xi).cross(xj - xi).norm(), 0, 1e-12 * radius * radius);
          impulse += settings.time_step * contact.force;
          ++steps_in_contact;
        }
    }
  const dem::Vector gained =
      simulation.particles().mass[0] * simulation.particles().velocity[0] - momentum_before;
  ASSERT_GT(steps_in_contact, 50);
  ASSERT_EQ(simulation.contact_statistics().n_particle_contacts, 0u) << "the pair separated";
  EXPECT_LT((impulse - gained).norm(), 1e-9 * gained.norm())
      << "recorded " << impulse.transpose() << ", gained " << gained.transpose();
}

TEST_P(ContactRecords, SphereAtRestOnAPlaneIsCarriedByItsWeight)
{
  dem::Walls walls;
  walls.planes.push_back({dem::Vector::Zero(), dem::Vector(0, 0, 1)});
  dem::ParticleSet particles;
  particles.add(dem::Vector(0, 0, radius), radius, density);
  dem::Simulation simulation(std::move(particles), std::move(walls), settings_for(GetParam(), 0.5));
  for (int step = 0; step < 20000; ++step)
    simulation.step();
  simulation.record_contact_forces(true);
  simulation.step();
  const auto contacts = simulation.contacts();
  ASSERT_EQ(contacts.size(), 1u);
  EXPECT_EQ(contacts[0].j, -1);
  const double weight = simulation.particles().mass[0] * 9.81;
  EXPECT_NEAR(contacts[0].force.z(), weight, 1e-6 * weight);
  EXPECT_NEAR(contacts[0].force.head<2>().norm(), 0, 1e-9 * weight);
  EXPECT_NEAR(contacts[0].point.z(), 0, 1e-3 * radius);
}

TEST(ContactRecords, UnrecordedImplicitStepIsRefused)
{
  dem::ParticleSet particles;
  particles.add(dem::Vector::Zero(), radius, density);
  dem::Simulation simulation(std::move(particles), dem::Walls{},
                             settings_for(dem::DashpotIntegration::implicit_update, 0.5));
  simulation.step();
  EXPECT_THROW(simulation.contacts(), std::logic_error);
  simulation.record_contact_forces(true);
  simulation.step();
  EXPECT_TRUE(simulation.contacts().empty());
}

INSTANTIATE_TEST_SUITE_P(BothDashpotIntegrations, ContactRecords,
                         ::testing::Values(dem::DashpotIntegration::explicit_update,
                                           dem::DashpotIntegration::implicit_update));

TEST(ContactRecords, ABranchAcrossThePeriodicEndsIsTheShortOne)
{
  // Two spheres pressed together across the ends of a 100 um period: the
  // branch from one centre to the other runs through the ends (10 um long),
  // not through the slice (90 um), as the contact stress needs.
  dem::SimulationSettings settings =
      settings_for(dem::DashpotIntegration::implicit_update, 0.2);
  settings.gravity = dem::Vector::Zero();
  settings.axial_period = 1e-4;
  dem::ParticleSet particles;
  particles.add(dem::Vector(0, 0.5e-4 - radius + 1e-8, 0), radius, density);
  particles.add(dem::Vector(0, -0.5e-4 + radius - 1e-8, 0), radius, density);
  dem::Simulation simulation(std::move(particles), dem::Walls{}, settings);
  simulation.record_contact_forces(true);
  simulation.step();
  const auto contacts = simulation.contacts();
  ASSERT_EQ(contacts.size(), 1u);
  const auto &contact = contacts[0];
  const dem::Vector &x_i = simulation.particles().position[contact.i];
  EXPECT_NEAR(contact.branch.norm(), 2 * radius - 2e-8, 1e-9);
  // The force pushes i away from j's image, along the branch.
  EXPECT_GT(contact.force.dot(contact.branch), 0);
  // The contact point lies between i and that image, at the ends.
  EXPECT_NEAR((x_i - contact.point).norm() + (x_i - contact.branch - contact.point).norm(),
              contact.branch.norm(), 1e-12);
  EXPECT_NEAR(std::abs(contact.point.y()), 0.5e-4, 1e-8);
}
