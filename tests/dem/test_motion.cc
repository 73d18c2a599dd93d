// Single spheres and small systems against mechanics: rolling and sliding on
// an incline, energy conservation, a sphere carried by a turning drum, and a
// small sphere falling through the gap between large fixed ones.

#include <dem/simulation.h>
#include <dem/test_scenes.h>

#include <gtest/gtest.h>

#include <cmath>
#include <random>

namespace
{
  constexpr double g = 9.81;
  constexpr double density = 3500;

  dem::SimulationSettings seed_settings(double time_step, double diameter)
  {
    dem::SimulationSettings settings;
    settings.time_step = time_step;
    settings.skin = 0.3 * diameter;
    return settings; // ContactParameters default to the seed's Table 1
  }

  /// The down-slope acceleration of a sphere on a plane inclined by @p angle,
  /// from the velocity gained between 1 and 3 ms.
  double incline_acceleration(double angle, bool spin_locked, dem::DashpotIntegration integration)
  {
    const double diameter = 50e-6;
    const double r = 0.5 * diameter;
    const dem::Vector normal(std::sin(angle), 0, std::cos(angle));
    const dem::Vector downslope(std::cos(angle), 0, -std::sin(angle));

    dem::ParticleSet particles;
    particles.add(r * normal, r, density);
    if (spin_locked)
      particles.inverse_inertia[0] = 0;
    dem::Walls walls;
    walls.planes.push_back({dem::Vector::Zero(), normal});
    auto settings = seed_settings(2e-8, diameter);
    settings.contact.dashpot_integration = integration;
    dem::Simulation simulation(std::move(particles), std::move(walls), settings);

    auto run_until = [&](double time) {
      while (simulation.time() < time - 1e-12)
        simulation.step();
      return simulation.particles().velocity[0].dot(downslope);
    };
    const double early = run_until(1e-3);
    const double late = run_until(3e-3);
    return (late - early) / 2e-3;
  }
} // namespace

TEST(Incline, RollsWithoutSlipBelowTheCriticalAngle)
{
  // tan(20 deg) = 0.36 < 7 mu / 2 = 1.75: a = 5/7 g sin(theta).
  const double angle = 20 * M_PI / 180;
  for (auto integration :
       {dem::DashpotIntegration::explicit_update, dem::DashpotIntegration::implicit_update})
    EXPECT_NEAR(incline_acceleration(angle, false, integration), 5.0 / 7.0 * g * std::sin(angle),
                0.01 * 5.0 / 7.0 * g * std::sin(angle));
}

TEST(Incline, SlidesAboveTheCriticalAngle)
{
  // tan(65 deg) = 2.14 > 1.75: a = g (sin(theta) - mu cos(theta)).
  const double angle = 65 * M_PI / 180;
  const double expected = g * (std::sin(angle) - 0.5 * std::cos(angle));
  EXPECT_NEAR(incline_acceleration(angle, false, dem::DashpotIntegration::implicit_update),
              expected, 0.01 * expected);
}

TEST(Incline, WithItsSpinLockedStaysBelowTanThetaEqualsMuAndSlidesAbove)
{
  const double sticking = 25 * M_PI / 180; // tan = 0.47 < mu = 0.5
  EXPECT_NEAR(incline_acceleration(sticking, true, dem::DashpotIntegration::implicit_update), 0.0,
              1e-3 * g);
  const double sliding = 35 * M_PI / 180; // tan = 0.70 > mu
  const double expected = g * (std::sin(sliding) - 0.5 * std::cos(sliding));
  EXPECT_NEAR(incline_acceleration(sliding, true, dem::DashpotIntegration::implicit_update),
              expected, 0.01 * expected);
}

TEST(Energy, ConservedWithoutDampingOrFriction)
{
  // 27 polydisperse spheres in a box, at 50 steps per contact time of the smallest pair.
  dem::Simulation simulation = dem::frictionless_box(3, 50);
  const double initial = simulation.energy().total();
  std::size_t contacts = 0;
  double largest_deviation = 0;
  for (int step = 0; step < 100000; ++step)
    {
      simulation.step();
      contacts += simulation.contact_statistics().n_particle_contacts +
                  simulation.contact_statistics().n_wall_contacts;
      largest_deviation =
          std::max(largest_deviation, std::abs(simulation.energy().total() / initial - 1));
    }
  EXPECT_GT(contacts, 20000u); // the particles did collide, many times
  EXPECT_LT(std::abs(simulation.energy().total() / initial - 1), 1e-4);
  EXPECT_LT(largest_deviation, 1e-3);
  EXPECT_EQ(simulation.n_lost_particles(), 0);
}

TEST(Energy, FrictionWithoutDampingNeverGivesEnergy)
{
  // The box of Energy.ConservedWithoutDampingOrFriction with friction and
  // still no damping, in both dashpot modes: the tangential springs store
  // energy (their share of the total is counted) and return it, and the
  // Coulomb cap, where a contact slides (and as its normal force vanishes at
  // the end of a contact, where the spring must let go), can only take it
  // away. So the total never rises above its start by more than the
  // frictionless box's error. (What a single contact returns is the law's:
  // the oblique impacts without damping.)
  for (auto integration :
       {dem::DashpotIntegration::explicit_update, dem::DashpotIntegration::implicit_update})
    for (double friction_coefficient : {0.5, 1e3})
      {
        dem::Simulation simulation =
            dem::undamped_box(3, 50, friction_coefficient, integration);
        const double initial = simulation.energy().total();
        double largest_rise = 0, largest_tangential_share = 0;
        for (int step = 0; step < 40000; ++step)
          {
            simulation.step();
            const dem::Energy energy = simulation.energy();
            largest_rise = std::max(largest_rise, energy.total() / initial - 1);
            largest_tangential_share =
                std::max(largest_tangential_share, energy.tangential_spring / initial);
          }
        EXPECT_GT(largest_tangential_share, 1e-3) << "the tangential springs were loaded";
        EXPECT_LT(largest_rise, 1e-4) << "mu = " << friction_coefficient;
        EXPECT_LT(simulation.energy().total(), 0.9 * initial) << "friction took energy";
        EXPECT_EQ(simulation.n_lost_particles(), 0);
      }
}

TEST(TurningDrum, SphereWithSpinLockedMovesWithTheWall)
{
  // Omega R = 1 mm/s; the sphere is carried up while tan(angle) < mu.
  const double diameter = 50e-6, radius = 1e-3, omega = 1.0;
  dem::ParticleSet particles;
  particles.add(dem::Vector(0, 0, -(radius - 0.5 * diameter)), 0.5 * diameter, density);
  particles.inverse_inertia[0] = 0;
  dem::Walls walls;
  walls.cylinder = dem::CylinderWall{radius};
  walls.angular_velocity = omega;
  dem::Simulation simulation(std::move(particles), std::move(walls), seed_settings(5e-8, diameter));
  while (simulation.time() < 0.2) // the wall turns by 0.2 rad: tan = 0.2 < mu
    simulation.step();
  // Without spin, the sphere translates with the wall at its contact point.
  const dem::Vector &x = simulation.particles().position[0];
  const dem::Vector contact = radius * dem::Vector(x.x(), 0, x.z()).normalized();
  const dem::Vector wall_velocity = simulation.walls().velocity_at(contact);
  EXPECT_NEAR((simulation.particles().velocity[0] - wall_velocity).norm(), 0.0,
              0.01 * wall_velocity.norm());
  const double polar = std::atan2(x.x(), -x.z()); // from the bottom, towards +x
  EXPECT_NEAR(polar, -0.2, 0.01);
}

TEST(TurningDrum, RollingSphereHasNoSlipAtItsContact)
{
  const double diameter = 50e-6, radius = 1e-3, omega = 1.0;
  dem::ParticleSet particles;
  particles.add(dem::Vector(0, 0, -(radius - 0.5 * diameter)), 0.5 * diameter, density);
  dem::Walls walls;
  walls.cylinder = dem::CylinderWall{radius};
  walls.angular_velocity = omega;
  dem::Simulation simulation(std::move(particles), std::move(walls), seed_settings(5e-8, diameter));
  while (simulation.time() < 0.05)
    simulation.step();
  const auto &p = simulation.particles();
  const dem::Vector &x = p.position[0];
  const dem::Vector outward = dem::Vector(x.x(), 0, x.z()).normalized();
  const dem::Vector contact = radius * outward;
  const dem::Vector surface_velocity = p.velocity[0] + p.angular_velocity[0].cross(contact - x);
  EXPECT_NEAR((surface_velocity - simulation.walls().velocity_at(contact)).norm(), 0.0,
              0.01 * omega * radius);
  EXPECT_EQ(simulation.contact_statistics().n_sliding, 0u);
}

namespace
{
  /// Drops a small sphere, off-centre, onto three large fixed ones whose gap
  /// it fits through (size ratio 5), and returns the time it takes to fall
  /// below their centres.
  double time_to_pass_gap(double time_step)
  {
    const double large = 25e-6, small = 5e-6;
    const double ring = large + 1.02 * small; // the gap holds the small sphere with 2 % to spare
    dem::ParticleSet particles;
    for (int k = 0; k < 3; ++k)
      {
        const double angle = 2 * M_PI * k / 3;
        particles.add(ring * dem::Vector(std::cos(angle), std::sin(angle), 0), large, density);
        particles.freeze(k);
      }
    particles.add(dem::Vector(0.6 * small, 0.2 * small, 2.5 * small + large), small, density);
    dem::Simulation simulation(std::move(particles), dem::Walls{},
                               seed_settings(time_step, 2 * small));
    while (simulation.particles().position[3].z() > -small && simulation.time() < 0.01)
      simulation.step();
    return simulation.time();
  }
} // namespace

TEST(Gap, SmallSphereFallsThroughAsItDoesAtATenTimesSmallerStep)
{
  const double coarse = time_to_pass_gap(1e-8);
  const double fine = time_to_pass_gap(1e-9);
  EXPECT_LT(fine, 0.01) << "the small sphere never passed at dt = 1e-9 s";
  EXPECT_LT(coarse, 0.01) << "the small sphere stuck at dt = 1e-8 s";
  EXPECT_NEAR(coarse, fine, 0.05 * fine);
}

TEST(TurningDrum, SphereTurningWithTheDrumNeverSlipsOnItsWall)
{
  // No gravity: the sphere co-rotates, pressed onto the wall by the
  // centrifugal force, and must stay in rigid rotation with the drum without
  // its contact sliding, on the exact cylinder and at the bottom of a valley
  // of the faceted shell (where a contact normal taken from one facet alone
  // would tilt by 1.9 degrees and push it sideways).
  for (const bool meshed : {false, true})
    {
      const double diameter = 50e-6, radius = 1e-3, omega = 200.0;
      // Touching the wall: in the mesh's case both facets of the valley at
      // its lowest vertex, whose planes lie at R cos(pi/96) from the axis.
      const double gap = meshed ? 0.5 * diameter / std::cos(M_PI / 96) : 0.5 * diameter;
      const dem::Vector x(0, 0, -(radius - gap));
      dem::ParticleSet particles;
      particles.add(x, 0.5 * diameter, density);
      particles.velocity[0] = dem::Vector(omega * x.z(), 0, -omega * x.x());
      particles.angular_velocity[0] = dem::Vector(0, omega, 0);
      dem::Walls walls;
      if (meshed)
        walls.mesh = dem::TriangleMesh::drum(radius, 4e-4, 96, false);
      else
        walls.cylinder = dem::CylinderWall{radius};
      walls.angular_velocity = omega;
      auto settings = seed_settings(5e-8, diameter);
      settings.gravity = dem::Vector::Zero();
      settings.contact.tangential_damping = 0; // it would absorb the slip the spring must not see
      dem::Simulation simulation(std::move(particles), std::move(walls), settings);
      std::size_t sliding_steps = 0;
      while (simulation.time() < 2 * M_PI / omega)
        {
          simulation.step();
          sliding_steps += simulation.contact_statistics().n_sliding;
        }
      const auto &p = simulation.particles();
      const dem::Vector wall_velocity =
          dem::Vector(omega * p.position[0].z(), 0, -omega * p.position[0].x());
      EXPECT_EQ(sliding_steps, 0u) << (meshed ? "mesh" : "cylinder");
      EXPECT_LT((p.velocity[0] - wall_velocity).norm(), 1e-3 * omega * radius)
          << (meshed ? "mesh" : "cylinder");
    }
}

TEST(TurningDrum, AnEndCapCarriesASphereRoundWithoutSlip)
{
  // Gravity along the axis presses a 50 um sphere onto the end cap, which
  // turns with the drum at 50 rad/s; the sphere starts in rigid rotation with
  // it, 0.5 mm from the axis, its spin locked at the drum's (free, the torque
  // of the friction at its contact would set it rolling, as a ball on a
  // turntable does). Friction must hold it there: the centripetal
  // force, m omega^2 rho (a quarter of mu m g), comes from the contact's
  // tangential spring, whose stretch points at the axis and turns with the
  // cap. A cap that did not turn with the shell would drag the sphere's
  // contact at omega rho: over a whole turn no contact slides and the
  // sphere's velocity stays the cap's, on a flat lateral wall and on the
  // mesh's end-cap fan alike.
  for (const bool meshed : {false, true})
    {
      const double diameter = 50e-6, omega = 50.0, rho = 0.5e-3, half_length = 0.2e-3;
      // At its resting overlap m g / k_n.
      const double weight = density * M_PI / 6 * std::pow(diameter, 3) * 9.81;
      const dem::Vector x(rho, -half_length + 0.5 * diameter - weight / 100, 0);
      dem::ParticleSet particles;
      particles.add(x, 0.5 * diameter, density);
      particles.velocity[0] = dem::Vector(omega * x.z(), 0, -omega * x.x());
      particles.angular_velocity[0] = dem::Vector(0, omega, 0);
      particles.inverse_inertia[0] = 0;
      dem::Walls walls;
      if (meshed)
        {
          walls.mesh = dem::TriangleMesh::drum(1e-3, 2 * half_length, 96, true);
          walls.mesh->face_the_axis();
        }
      else
        {
          walls.cylinder = dem::CylinderWall{1e-3};
          walls.planes.push_back({dem::Vector(0, -half_length, 0), dem::Vector(0, 1, 0)});
        }
      walls.angular_velocity = omega;
      auto settings = seed_settings(5e-8, diameter);
      settings.gravity = dem::Vector(0, -9.81, 0);
      dem::Simulation simulation(std::move(particles), std::move(walls), settings);
      std::size_t sliding_steps = 0;
      while (simulation.time() < 2 * M_PI / omega)
        {
          simulation.step();
          sliding_steps += simulation.contact_statistics().n_sliding;
        }
      const auto &p = simulation.particles();
      const dem::Vector cap_velocity(omega * p.position[0].z(), 0, -omega * p.position[0].x());
      EXPECT_EQ(sliding_steps, 0u) << (meshed ? "mesh" : "plane");
      EXPECT_LT((p.velocity[0] - cap_velocity).norm(), 1e-3 * omega * rho)
          << (meshed ? "mesh" : "plane");
      EXPECT_NEAR(std::hypot(p.position[0].x(), p.position[0].z()), rho, 1e-3 * rho)
          << (meshed ? "mesh" : "plane");
    }
}

TEST(StaticColumn, EachOverlapCarriesTheWeightAboveIt)
{
  // Ten 10 um spheres stacked on a floor under gravity, the seed's law: at
  // rest the contact below sphere k carries the weight of it and of those
  // above, so its overlap is (n - k) m g / k_n (1.8e-13 m per sphere), the
  // floor's n m g / k_n.
  for (auto integration :
       {dem::DashpotIntegration::explicit_update, dem::DashpotIntegration::implicit_update})
    {
      constexpr int n = 10;
      const double d = 10e-6;
      dem::ParticleSet particles;
      for (int k = 0; k < n; ++k)
        particles.add(dem::Vector(0, 0, 0.5 * d + k * d), 0.5 * d, density);
      dem::Walls walls;
      walls.planes.push_back({dem::Vector::Zero(), dem::Vector::UnitZ()});
      dem::SimulationSettings settings = seed_settings(5e-9, d);
      settings.contact.dashpot_integration = integration;
      dem::Simulation simulation(std::move(particles), std::move(walls), settings);
      for (int step = 0; step < 100000; ++step) // 0.5 ms
        simulation.step();
      const auto &x = simulation.particles().position;
      const double weight = simulation.particles().mass[0] * g;
      const double k_n = settings.contact.normal_stiffness;
      EXPECT_NEAR(0.5 * d - x[0].z(), n * weight / k_n, 1e-6 * n * weight / k_n);
      for (int k = 1; k < n; ++k)
        EXPECT_NEAR(d - (x[k].z() - x[k - 1].z()), (n - k) * weight / k_n,
                    1e-6 * n * weight / k_n)
            << "below sphere " << k;
      for (int k = 0; k < n; ++k)
        EXPECT_EQ(x[k].x(), 0.0);
    }
}
