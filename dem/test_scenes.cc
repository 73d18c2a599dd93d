#include <dem/test_scenes.h>

#include <cmath>
#include <random>

namespace dem
{
  namespace
  {
    constexpr double density = impact_law::density;
    constexpr double d_min = 10e-6;
    constexpr double stiffness = impact_law::normal_stiffness;
  } // namespace

  HeadOnCollision simulate_head_on_collision(DashpotIntegration integration, double zeta,
                                             double steps_per_contact, double onset_phase)
  {
    const double speed = 0.05;
    const double r = 0.5 * d_min;
    ParticleSet particles;
    particles.add(Vector(-r, 0, 0), r, density);
    particles.add(Vector(r, 0, 0), r, density);
    const double reduced_mass = 0.5 * particles.mass[0];
    const double contact_time = M_PI * std::sqrt(reduced_mass / stiffness);

    SimulationSettings settings;
    settings.time_step = contact_time / steps_per_contact;
    settings.contact.normal_stiffness = stiffness;
    settings.contact.tangential_stiffness = 0.8 * stiffness;
    settings.contact.normal_damping = 2 * zeta * std::sqrt(reduced_mass * stiffness);
    settings.contact.tangential_damping = settings.contact.normal_damping;
    settings.contact.dashpot_integration = integration;
    settings.gravity = Vector::Zero();
    settings.skin = 0.3 * d_min;

    // The gap closes in 2 + (1 - onset_phase) steps.
    const double gap = (3 - onset_phase) * speed * settings.time_step;
    particles.position[0].x() -= 0.5 * gap;
    particles.position[1].x() += 0.5 * gap;
    particles.velocity[0] = Vector(0.5 * speed, 0, 0);
    particles.velocity[1] = Vector(-0.5 * speed, 0, 0);

    Simulation simulation(std::move(particles), Walls{}, settings);
    HeadOnCollision result{0, true, 0};
    double separation_speed = -speed;
    for (int step = 0; step < 20 * steps_per_contact + 10; ++step)
      {
        simulation.step();
        const auto &v = simulation.particles().velocity;
        const double now = v[1].x() - v[0].x();
        // A repulsive-only contact can only increase the speed of separation.
        if (now < separation_speed - 1e-12 * speed)
          result.never_attractive = false;
        separation_speed = now;
        result.steps_in_contact += simulation.contact_statistics().n_particle_contacts;
      }
    result.restitution = separation_speed / speed;
    return result;
  }

  Impact SeedPair::impact_at(double degrees) const
  {
    Impact impact;
    impact.first_diameter = first_diameter;
    impact.second_diameter = second_diameter;
    impact.damping_ratio = damping_ratio;
    impact.angle = degrees * M_PI / 180;
    return impact;
  }

  const std::array<SeedPair, 4> &seed_pairs()
  {
    static const std::array<SeedPair, 4> pairs{
        {{"10-10 um", 10e-6, 10e-6, 2.61, 1.0},
         {"10-50 um", 10e-6, 50e-6, 1.85, std::sqrt(250.0 / 126)},
         {"10 um-wall", 10e-6, 0.0, 1.85, std::sqrt(2.0)},
         {"50-50 um", 50e-6, 50e-6, 0.234, std::sqrt(125.0)}}};
    return pairs;
  }

  ImpactOutcome simulate_impact(DashpotIntegration integration, const Impact &impact)
  {
    using impact_law::friction_coefficient, impact_law::normal_stiffness, impact_law::speed,
        impact_law::tangential_stiffness;
    const bool on_wall = impact.second_diameter == 0;
    const double r0 = 0.5 * impact.first_diameter, r1 = 0.5 * impact.second_diameter;
    ParticleSet particles;
    particles.add(Vector(-r0, 0, 0), r0, density);
    if (!on_wall)
      particles.add(Vector(r1, 0, 0), r1, density);
    const double m0 = particles.mass[0];
    const double m1 = on_wall ? INFINITY : particles.mass[1];
    const double reduced_mass = on_wall ? m0 : m0 * m1 / (m0 + m1);

    SimulationSettings settings;
    settings.time_step =
        M_PI * std::sqrt(reduced_mass / normal_stiffness) / impact.steps_per_contact;
    settings.contact.normal_stiffness = normal_stiffness;
    settings.contact.tangential_stiffness = tangential_stiffness;
    settings.contact.friction_coefficient = friction_coefficient;
    settings.contact.normal_damping =
        2 * impact.damping_ratio * std::sqrt(reduced_mass * normal_stiffness);
    settings.contact.tangential_damping = settings.contact.normal_damping;
    settings.contact.dashpot_integration = integration;
    settings.gravity = Vector::Zero();
    settings.skin = 0.3 * d_min;

    // The first sphere at lower x, the normal n = -x from the second (or the
    // wall) to it; the approach velocity V at `angle` from -n, in the x-z plane.
    const Vector normal(-1, 0, 0), tangent(0, 0, 1);
    const Vector approach = speed * Vector(std::cos(impact.angle), 0, std::sin(impact.angle));
    // The gap closes in 2 + (1 - onset_phase) steps.
    const double gap = (3 - impact.onset_phase) * approach.x() * settings.time_step;
    Walls walls;
    if (on_wall)
      {
        particles.position[0].x() -= gap;
        particles.velocity[0] = approach;
        walls.planes.push_back({Vector::Zero(), normal});
      }
    else
      {
        particles.position[0].x() -= 0.5 * gap;
        particles.position[1].x() += 0.5 * gap;
        particles.velocity[0] = m1 / (m0 + m1) * approach;
        particles.velocity[1] = -m0 / (m0 + m1) * approach;
      }

    Simulation simulation(std::move(particles), std::move(walls), settings);
    // On until the contact has ended and stayed ended for a few steps.
    bool touched = false;
    int steps_apart = 0;
    for (int step = 0; step < 50 * impact.steps_per_contact + 10 && steps_apart < 5; ++step)
      {
        simulation.step();
        const auto &statistics = simulation.contact_statistics();
        const bool touching = statistics.n_particle_contacts + statistics.n_wall_contacts > 0;
        touched = touched || touching;
        steps_apart = touched && !touching ? steps_apart + 1 : 0;
      }

    const ParticleSet &after = simulation.particles();
    Vector velocity = after.velocity[0] - r0 * after.angular_velocity[0].cross(normal);
    if (!on_wall)
      velocity -= after.velocity[1] + r1 * after.angular_velocity[1].cross(normal);
    const double tangential_before = approach.dot(tangent);
    return {-velocity.dot(normal) / approach.dot(normal),
            tangential_before != 0 ? -velocity.dot(tangent) / tangential_before : 0.0,
            after.angular_velocity[0].norm() * r0 / speed};
  }

  Simulation frictionless_box(std::uint64_t seed, double steps_per_contact)
  {
    return undamped_box(seed, steps_per_contact, 0, DashpotIntegration::implicit_update);
  }

  Simulation undamped_box(std::uint64_t seed, double steps_per_contact,
                          double friction_coefficient, DashpotIntegration integration)
  {
    ParticleSet particles;
    std::mt19937_64 random(seed);
    std::uniform_real_distribution<double> unit(-1, 1);
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j)
        for (int k = 0; k < 3; ++k)
          {
            const double d = d_min * (1 + 0.5 * ((i + j + k) % 3));
            particles.add(Vector(i, j, k) * 2.2 * d_min, 0.5 * d, density);
            particles.velocity.back() = 0.2 * Vector(unit(random), unit(random), unit(random));
          }
    Walls walls;
    const double low = -1.5 * d_min, high = 5.9 * d_min;
    for (int d = 0; d < 3; ++d)
      {
        Vector normal = Vector::Zero();
        normal[d] = 1;
        walls.planes.push_back({Vector::Constant(low), normal});
        walls.planes.push_back({Vector::Constant(high), -normal});
      }
    const double reduced_mass = 0.5 * density * M_PI / 6 * std::pow(d_min, 3);
    SimulationSettings settings;
    settings.time_step = M_PI * std::sqrt(reduced_mass / stiffness) / steps_per_contact;
    settings.contact.normal_damping = 0;
    settings.contact.tangential_damping = 0;
    settings.contact.friction_coefficient = friction_coefficient;
    settings.contact.dashpot_integration = integration;
    settings.skin = 0.3 * d_min;
    return Simulation(std::move(particles), std::move(walls), settings);
  }
} // namespace dem
