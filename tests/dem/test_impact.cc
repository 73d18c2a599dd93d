// Oblique impacts of spheres on spheres and on a wall: the engine's normal and
// tangential restitution and spin, with explicit and with implicit dashpots,
// against a fine-step integration of the law written apart from the engine's
// code (tests/support/impact_reference.h).

#include <dem/contact_history.h>
#include <tests/support/impact_reference.h>

#include <gtest/gtest.h>

#include <cmath>
#include <sstream>

namespace
{
  using dem::Vector;
  using reference::reference_impact;

  std::string describe(const dem::Impact &impact)
  {
    std::ostringstream text;
    text << impact.first_diameter * 1e6 << " um on "
         << (impact.second_diameter == 0 ? std::string("a wall")
                                         : std::to_string(impact.second_diameter * 1e6) + " um")
         << ", zeta " << impact.damping_ratio << ", " << impact.angle * 180 / M_PI
         << " deg, onset phase " << impact.onset_phase << ", " << impact.steps_per_contact
         << " steps per contact";
    return text.str();
  }

  /// (first diameter, second diameter (0: a wall)) of the seed's smallest
  /// pair, an unequal pair and the smallest sphere on a wall.
  class ObliqueImpact : public ::testing::TestWithParam<std::tuple<double, double>>
  {
  };
} // namespace

TEST(ReferenceImpact, ConvergesAndMatchesTheClosedFormRestitution)
{
  // The reference itself, head-on, against the clipped spring-dashpot's
  // closed form; and obliquely, against itself at twice the steps.
  for (double zeta : {0.234, 2.6})
    {
      dem::Impact head_on;
      head_on.damping_ratio = zeta;
      EXPECT_NEAR(reference_impact(head_on, 20000).normal_restitution,
                  dem::clipped_restitution(zeta), 1e-3)
          << "zeta " << zeta;
      dem::Impact oblique = head_on;
      oblique.angle = M_PI / 4;
      const auto coarse = reference_impact(oblique, 20000);
      const auto fine = reference_impact(oblique, 40000);
      EXPECT_NEAR(coarse.tangential_restitution, fine.tangential_restitution, 1e-3);
      EXPECT_NEAR(coarse.spin, fine.spin, 1e-3);
    }
}

TEST_P(ObliqueImpact, BothDashpotIntegrationsFollowTheLawAtEveryAngleAndOnset)
{
  // Without damping (the tangential spring alone stores and returns the
  // energy of the tangential motion, and the Coulomb cap takes it), for the
  // seed's largest pair's damping ratio and its smallest pair's
  // (overdamped), at 15 to 60 degrees and four onsets within a step: e_n, e_t
  // and the spin of the two modes within 0.01 of each other at 200 steps per
  // contact, and within 0.01 of the reference at 800. The scheme is first
  // order where a contact turns from sliding to sticking within a step: at
  // zeta = 2.6 and 30 degrees (tan 30 = 0.58, near mu = 0.5) that step's
  // place shifts the spring's load, up to 0.03 in e_t at 200 steps (0.014
  // at 400, 0.004 at 1,600; docs/dem.md has the table).
  const auto [first, second] = GetParam();
  for (double zeta : {0.0, 0.234, 2.6})
    for (double degrees : {15.0, 30.0, 45.0, 60.0})
      {
        dem::Impact impact;
        impact.first_diameter = first;
        impact.second_diameter = second;
        impact.damping_ratio = zeta;
        impact.angle = degrees * M_PI / 180;
        const dem::ImpactOutcome reference = reference_impact(impact, 20000);
        for (double phase : {0.0, 0.25, 0.5, 0.75})
          for (const auto &[steps, to_reference] : {std::pair{200.0, 0.03}, std::pair{800.0, 0.01}})
            {
              impact.onset_phase = phase;
              impact.steps_per_contact = steps;
              const auto explicit_ =
                  dem::simulate_impact(dem::DashpotIntegration::explicit_update, impact);
              const auto implicit =
                  dem::simulate_impact(dem::DashpotIntegration::implicit_update, impact);
              for (const auto &[mode, outcome] :
                   {std::pair{"explicit", explicit_}, std::pair{"implicit", implicit}})
                {
                  EXPECT_NEAR(outcome.normal_restitution, reference.normal_restitution,
                              to_reference)
                      << mode << ", " << describe(impact);
                  EXPECT_NEAR(outcome.tangential_restitution, reference.tangential_restitution,
                              to_reference)
                      << mode << ", " << describe(impact);
                  EXPECT_NEAR(outcome.spin, reference.spin, to_reference)
                      << mode << ", " << describe(impact);
                }
              // Without damping the modes differ only in how they find the
              // step of the slide-stick transition: 0.013 apart in e_t at
              // 45 degrees and 200 steps, both within the reference's bounds.
              const double between_modes = zeta > 0 ? 0.01 : 0.015;
              EXPECT_NEAR(explicit_.normal_restitution, implicit.normal_restitution, 0.01)
                  << describe(impact);
              EXPECT_NEAR(explicit_.tangential_restitution, implicit.tangential_restitution,
                          between_modes)
                  << describe(impact);
              EXPECT_NEAR(explicit_.spin, implicit.spin, between_modes) << describe(impact);
            }
      }
}

INSTANTIATE_TEST_SUITE_P(PairsAndWall, ObliqueImpact,
                         ::testing::Values(std::make_tuple(10e-6, 10e-6),
                                           std::make_tuple(10e-6, 50e-6),
                                           std::make_tuple(10e-6, 0.0)));

TEST(ObliqueImpact, TheSeedsPairsFollowTheLawAtTheCasesTimeStep)
{
  // One time step, 7.5 steps per contact of the smallest pair (the cases'
  // 4e-8 s with the seed's law, the ci and quick presets with theirs), gives
  // each of the seed's pairs its own resolution: 10-50 um and a 10 um sphere
  // on a wall sqrt(2) times more steps, 50-50 um sqrt(125) times. With
  // implicit dashpots and each pair's damping ratio under the seed's constant
  // gamma, every contact's restitution follows the law's fine-step
  // integration at every onset within a step: e_n within 0.02, e_t and spin
  // within 0.05.
  for (const dem::SeedPair &pair : dem::seed_pairs())
    for (double degrees : {0.0, 15.0, 30.0, 45.0, 60.0})
      {
        dem::Impact impact = pair.impact_at(degrees);
        const dem::ImpactOutcome law = reference_impact(impact, 20000);
        impact.steps_per_contact = 7.5 * pair.steps_ratio;
        for (int phase = 0; phase < 16; ++phase)
          {
            impact.onset_phase = phase / 16.0;
            const dem::ImpactOutcome engine =
                dem::simulate_impact(dem::DashpotIntegration::implicit_update, impact);
            EXPECT_NEAR(engine.normal_restitution, law.normal_restitution, 0.02)
                << describe(impact);
            if (degrees > 0)
              {
                EXPECT_NEAR(engine.tangential_restitution, law.tangential_restitution, 0.05)
                    << describe(impact);
              }
            EXPECT_NEAR(engine.spin, law.spin, 0.05) << describe(impact);
          }
      }
}

namespace
{
  /// Total angular momentum about the origin, orbital and spin [kg m^2/s].
  Vector angular_momentum(const dem::ParticleSet &particles)
  {
    Vector total = Vector::Zero();
    for (std::size_t i = 0; i < particles.size(); ++i)
      if (particles.inverse_mass[i] > 0)
        total += particles.mass[i] * particles.position[i].cross(particles.velocity[i]) +
                 particles.angular_velocity[i] / particles.inverse_inertia[i];
    return total;
  }

  /// A 10 um and a 30 um sphere meeting about 45 degrees off centre, at 200
  /// steps per contact, with the seed's law.
  dem::Simulation oblique_pair(dem::DashpotIntegration integration)
  {
    dem::ParticleSet particles;
    particles.add(Vector(-5.005e-6, 0, 0), 5e-6, 3500);
    particles.add(Vector(15.005e-6, 0.5e-6, 0), 15e-6, 3500);
    particles.velocity[0] = Vector(0.04, 0, 0.03);
    particles.velocity[1] = Vector(-0.01, 0, -0.02);
    const double reduced_mass = 1 / (particles.inverse_mass[0] + particles.inverse_mass[1]);
    dem::SimulationSettings settings;
    settings.time_step = M_PI * std::sqrt(reduced_mass / 100) / 200;
    settings.contact.dashpot_integration = integration;
    settings.gravity = Vector::Zero();
    settings.skin = 3e-6;
    return dem::Simulation(std::move(particles), dem::Walls{}, settings);
  }
} // namespace

TEST(ObliqueImpact, AngularMomentumIsConservedThroughTheContact)
{
  // Equal and opposite forces at the ends of the branch vector, and torques
  // -a_i n x f_t with a_i + a_j = |x_i - x_j|: the total angular momentum
  // about any point is conserved by every force evaluation and impulse.
  for (auto integration :
       {dem::DashpotIntegration::explicit_update, dem::DashpotIntegration::implicit_update})
    {
      dem::Simulation simulation = oblique_pair(integration);
      const Vector before = angular_momentum(simulation.particles());
      std::size_t contacts = 0;
      double largest_spin = 0;
      for (int step = 0; step < 2000; ++step)
        {
          simulation.step();
          contacts += simulation.contact_statistics().n_particle_contacts;
          largest_spin = std::max(largest_spin, simulation.particles().angular_velocity[0].norm());
        }
      EXPECT_GT(contacts, 50u);
      EXPECT_GT(largest_spin * 5e-6, 0.01 * 0.05) << "the contact spun the spheres";
      const Vector after = angular_momentum(simulation.particles());
      EXPECT_LT((after - before).norm(), 1e-10 * before.norm())
          << "before " << before.transpose() << ", after " << after.transpose();
    }
}

TEST(TangentialHistory, TurnsWithAPairTurnedRigidly)
{
  // A preloaded contact whose pair turns rigidly at omega (both spins omega,
  // the line of centres turning with them), stepped as the force stage steps
  // it (turned with the mean spin, then kept in the tangent plane of the
  // turned normal): after 2,000 steps of 5e-5 rad, 0.1 rad in all, about an
  // axis across the normal and the preload and along neither, its spring
  // holds the exact rotation of its preload, R(omega t) xi_0, to 1e-10
  // relative. The projection alone, without the turn, misses it by O(angle^2)
  // a step across the normal and loses the twist about it.
  const Vector omega = Vector(0.3, -1.1, 0.7).normalized() * 1e3; // rad/s
  const double dt = 5e-8;
  const Vector n0 = Vector(1, 0.2, -0.4).normalized();
  Vector xi0 = Vector(0.1, 1, 0.3);
  xi0 = 2e-9 * (xi0 - xi0.dot(n0) * n0).normalized();
  auto exact = [&](const Vector &v, double t) {
    const double angle = omega.norm() * t;
    const Vector k = omega.normalized();
    return Vector(v * std::cos(angle) + k.cross(v) * std::sin(angle) +
                  k * k.dot(v) * (1 - std::cos(angle)));
  };
  Vector xi = xi0, projected_only = xi0;
  for (int step = 1; step <= 2000; ++step)
    {
      const Vector n = exact(n0, step * dt);
      xi = dem::rotate_into_tangent_plane(dem::turned_with_frame(xi, dt * omega), n);
      projected_only = dem::rotate_into_tangent_plane(projected_only, n);
    }
  const Vector expected = exact(xi0, 2000 * dt);
  EXPECT_LT((xi - expected).norm(), 1e-10 * xi0.norm());
  EXPECT_GT((projected_only - expected).norm(), 1e-3 * xi0.norm()) << "the turn matters";
}

TEST(PeakOverlap, IsTheDeepestOfEveryStepSinceItWasLastTaken)
{
  // An undamped head-on impact of two 10 um spheres at 0.05 m/s: the overlap
  // peaks at v sqrt(m*/k_n) half a contact time in, and is zero again once
  // they have parted; the peak taken then is the deepest, and the next one
  // starts from zero.
  dem::ParticleSet particles;
  particles.add(Vector(-5.001e-6, 0, 0), 5e-6, 3500);
  particles.add(Vector(5.001e-6, 0, 0), 5e-6, 3500);
  particles.velocity[0] = Vector(0.025, 0, 0);
  particles.velocity[1] = Vector(-0.025, 0, 0);
  const double reduced_mass = 0.5 * particles.mass[0];
  dem::SimulationSettings settings;
  settings.time_step = M_PI * std::sqrt(reduced_mass / 100) / 200;
  settings.contact.normal_damping = 0;
  settings.contact.tangential_damping = 0;
  settings.gravity = Vector::Zero();
  settings.skin = 3e-6;
  dem::Simulation simulation(std::move(particles), dem::Walls{}, settings);
  for (int step = 0; step < 1000; ++step)
    simulation.step();
  ASSERT_EQ(simulation.contact_statistics().n_particle_contacts, 0u);
  EXPECT_EQ(simulation.contact_statistics().largest_overlap, 0.0);
  const auto peak = simulation.take_peak_overlap();
  EXPECT_NEAR(peak.overlap, 0.05 * std::sqrt(reduced_mass / 100), 1e-3 * peak.overlap);
  EXPECT_GE(peak.particle, 0);
  EXPECT_GT(peak.step, 0);
  EXPECT_EQ(simulation.take_peak_overlap().overlap, 0.0);
}
