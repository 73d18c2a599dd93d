#include <base/input_error.h>
#include <dem/contact_law.h>
#include <dem/simulation.h>
#include <dem/stability.h>

#include <gtest/gtest.h>

#include <cmath>

// Hertz-Mindlin against Hertz's theory, written here: the contact time and
// deepest overlap of an elastic impact, the restitution that its dashpots
// keep at every impact velocity, rolling and sliding on an incline; and the
// per-class-pair coefficients of the contact law.

namespace
{
  constexpr double density = 3500;
  constexpr double young_modulus = 1.8e8;
  constexpr double poisson_ratio = 0.3;

  /// E* of two bodies of one material.
  constexpr double effective_young_modulus =
      young_modulus / (2 * (1 - poisson_ratio * poisson_ratio));

  /// Hertz's elastic impact at speed v: delta_max from m* v^2 / 2 =
  /// int_0^delta_max K x^(3/2) dx = 2/5 K delta_max^(5/2), K = 4/3 E* sqrt(R*);
  /// and the contact time 2 (delta_max / v) int_0^1 (1 - x^(5/2))^(-1/2) dx,
  /// the integral sqrt(pi) Gamma(7/5) / Gamma(9/10).
  struct HertzImpact
  {
    double deepest_overlap;
    double contact_time;
  };
  HertzImpact hertz_impact(double reduced_mass, double effective_radius, double v)
  {
    const double k = 4.0 / 3.0 * effective_young_modulus * std::sqrt(effective_radius);
    const double deepest = std::pow(5.0 * reduced_mass * v * v / (4.0 * k), 0.4);
    const double integral = std::sqrt(M_PI) * std::tgamma(1.4) / std::tgamma(0.9);
    return {deepest, 2 * integral * deepest / v};
  }

  dem::SimulationSettings hertz_settings(double restitution, double friction,
                                         dem::DashpotIntegration integration)
  {
    dem::SimulationSettings settings;
    settings.contact.contact_model = dem::ContactModel::hertz_mindlin;
    settings.contact.young_modulus = young_modulus;
    settings.contact.poisson_ratio = poisson_ratio;
    settings.contact.restitution_coefficient = restitution;
    settings.contact.friction_coefficient = friction;
    settings.contact.dashpot_integration = integration;
    settings.gravity = dem::Vector::Zero();
    return settings;
  }

  struct Measured
  {
    double restitution;
    double contact_time;
    double deepest_overlap;
  };

  /// A head-on impact of a sphere of @p diameter on an equal one (or on a
  /// flat wall) at @p speed, at @p steps steps per Hertz's contact time.
  Measured head_on(double diameter, bool on_wall, double speed, double restitution,
                   dem::DashpotIntegration integration, double steps = 400)
  {
    const double r = 0.5 * diameter;
    dem::ParticleSet particles;
    particles.add(dem::Vector(-r - 1e-3 * r, 0, 0), r, density);
    dem::Walls walls;
    if (on_wall)
      walls.planes.push_back({dem::Vector::Zero(), dem::Vector(-1, 0, 0)});
    else
      particles.add(dem::Vector(r + 1e-3 * r, 0, 0), r, density);
    const double reduced_mass = on_wall ? particles.mass[0] : 0.5 * particles.mass[0];
    const double effective_radius = on_wall ? r : 0.5 * r;
    // Each sphere (or the one on the wall) moves in, meeting at `speed`.
    const double share = on_wall ? 1.0 : 0.5;
    particles.velocity[0] = dem::Vector(share * speed, 0, 0);
    if (!on_wall)
      particles.velocity[1] = dem::Vector(-share * speed, 0, 0);

    dem::SimulationSettings settings = hertz_settings(restitution, 0.5, integration);
    settings.time_step = hertz_impact(reduced_mass, effective_radius, speed).contact_time / steps;
    settings.skin = 0.3 * diameter;
    dem::Simulation simulation(std::move(particles), std::move(walls), settings);
    Measured result{0, 0, 0};
    bool touched = false;
    for (int step = 0; step < 100 * steps; ++step)
      {
        simulation.step();
        const auto &statistics = simulation.contact_statistics();
        const bool touching = statistics.n_particle_contacts + statistics.n_wall_contacts > 0;
        if (touching)
          {
            touched = true;
            result.contact_time += settings.time_step;
            result.deepest_overlap = std::max(result.deepest_overlap, statistics.largest_overlap);
          }
        else if (touched)
          break;
      }
    const auto &v = simulation.particles().velocity;
    const double separation = on_wall ? -v[0].x() : v[1].x() - v[0].x();
    result.restitution = separation / speed;
    return result;
  }

  const dem::DashpotIntegration both_integrations[] = {dem::DashpotIntegration::explicit_update,
                                                       dem::DashpotIntegration::implicit_update};
} // namespace

TEST(HertzMindlin, AnElasticImpactLastsHertzsContactTimeAndReachesHisDeepestOverlap)
{
  for (const auto integration : both_integrations)
    for (const bool on_wall : {false, true})
      for (const double speed : {0.05, 0.5})
        {
          const double r = 5e-6;
          const double mass = density * 4.0 / 3.0 * M_PI * r * r * r;
          const HertzImpact theory =
              hertz_impact(on_wall ? mass : 0.5 * mass, on_wall ? r : 0.5 * r, speed);
          const Measured engine = head_on(2 * r, on_wall, speed, 1.0, integration);
          const std::string where =
              std::string(on_wall ? "wall" : "pair") + " at " + std::to_string(speed) + " m/s";
          // 400 steps per contact: the count is within a step of it.
          EXPECT_NEAR(engine.contact_time / theory.contact_time, 1.0, 0.003) << where;
          EXPECT_NEAR(engine.deepest_overlap / theory.deepest_overlap, 1.0, 0.002) << where;
          EXPECT_NEAR(engine.restitution, 1.0, 1e-3) << where;
        }
}

TEST(HertzMindlin, EveryImpactVelocityReboundsWithTheSetRestitution)
{
  // The dashpots gamma = 2 sqrt(5/6) b sqrt(S m*) scale with the stiffness
  // so that the restitution is the same at every speed: the law's point.
  for (const auto integration : both_integrations)
    for (const double restitution : {0.2, 0.5, 0.8})
      for (const double speed : {0.01, 0.1, 1.0})
        for (const bool on_wall : {false, true})
          EXPECT_NEAR(head_on(10e-6, on_wall, speed, restitution, integration, 200).restitution,
                      restitution, 0.002)
              << "e = " << restitution << " at " << speed << " m/s"
              << (on_wall ? " on a wall" : "");
}

TEST(HertzMindlin, TheRestitutionMapMatchesAFineStepIntegrationOfHertzsLaw)
{
  // The law's b for e, then Hertz's damped law for a 10 um pair at 0.1 m/s
  // integrated here with velocity Verlet at 20,000 steps per contact.
  for (const double restitution : {0.1, 0.5, 0.9})
    {
      const double b = dem::hertz_damping_for_restitution(restitution);
      const double r = 5e-6, mass = density * 4.0 / 3.0 * M_PI * r * r * r;
      const double reduced_mass = 0.5 * mass, effective_radius = 0.5 * r, speed = 0.1;
      const double h = hertz_impact(reduced_mass, effective_radius, speed).contact_time / 20000;
      auto force = [&](double x, double u) {
        if (x <= 0)
          return 0.0;
        const double a = std::sqrt(effective_radius * x);
        const double stiffness = 2 * effective_young_modulus * a;
        return 4.0 / 3.0 * effective_young_modulus * a * x +
               2 * std::sqrt(5.0 / 6.0) * b * std::sqrt(stiffness * reduced_mass) * u;
      };
      double x = 0, u = speed;
      double f = 0;
      for (int step = 0; step < 10000000; ++step)
        {
          const double half = u - 0.5 * h * f / reduced_mass;
          x += h * half;
          // The dashpot at the half step's velocity, implicit enough at this step.
          f = std::max(0.0, force(x, half));
          u = half - 0.5 * h * f / reduced_mass;
          if (step > 10 && f == 0)
            break;
        }
      EXPECT_NEAR(-u / speed, restitution, 2e-3) << "e = " << restitution;
    }
}

namespace
{
  /// The down-slope acceleration of a 50 um sphere on a plane inclined by
  /// @p angle, from the velocity gained between 1 and 3 ms, under gravity.
  double hertz_incline_acceleration(double angle, const std::string &class_pairs)
  {
    const double r = 25e-6;
    const dem::Vector normal(std::sin(angle), 0, std::cos(angle));
    const dem::Vector downslope(std::cos(angle), 0, -std::sin(angle));
    dem::ParticleSet particles;
    particles.add(r * normal, r, density);
    dem::Walls walls;
    walls.planes.push_back({dem::Vector::Zero(), normal});
    dem::SimulationSettings settings =
        hertz_settings(0.5, 0.5, dem::DashpotIntegration::implicit_update);
    settings.contact.class_pair_coefficients = class_pairs;
    settings.gravity = dem::Vector(0, 0, -9.81);
    settings.time_step = 2e-8;
    settings.skin = 0.3 * 2 * r;
    dem::Simulation simulation(std::move(particles), std::move(walls), settings);
    auto run_until = [&](double time) {
      while (simulation.time() < time - 1e-12)
        simulation.step();
      return simulation.particles().velocity[0].dot(downslope);
    };
    const double early = run_until(1e-3);
    return (run_until(3e-3) - early) / 2e-3;
  }
} // namespace

TEST(HertzMindlin, RollsWithoutSlipOnAnInclineAndSlidesWhereTheWallsFrictionIsLow)
{
  // tan(20 deg) = 0.36 < 7 mu / 2: a sphere rolls, a = 5/7 g sin(theta);
  // with the class's wall friction 0.1 (7 mu / 2 = 0.35) it slides,
  // a = g (sin(theta) - mu cos(theta)).
  const double g = 9.81, angle = 20 * M_PI / 180;
  const double rolling = 5.0 / 7.0 * g * std::sin(angle);
  EXPECT_NEAR(hertz_incline_acceleration(angle, ""), rolling, 0.01 * rolling);
  const double sliding = g * (std::sin(angle) - 0.1 * std::cos(angle));
  EXPECT_NEAR(hertz_incline_acceleration(angle, "0 wall: friction coefficient 0.1"), sliding,
              0.01 * sliding);
}

TEST(ClassPairCoefficients, EachPairOfClassesHasItsOwnFriction)
{
  // A sphere of class 1 hits a fixed one of class 0 at 45 degrees; the pair
  // 0-1 is frictionless, so the impact leaves it without spin, while the
  // same impact on a class-1 sphere (pair 1-1, mu = 0.5) spins it.
  auto spin_after = [](std::int32_t target_class) {
    const double r = 5e-6;
    dem::ParticleSet particles;
    particles.add(dem::Vector(0, 0, 0), r, density, target_class);
    particles.freeze(0);
    const dem::Vector normal = dem::Vector(-1, 0, 1).normalized();
    particles.add((2 * r + 1e-8) * normal, r, density, 1);
    particles.velocity[1] = dem::Vector(0, 0, -0.05);
    dem::SimulationSettings settings;
    settings.contact.class_pair_coefficients = "0 1: friction coefficient 0";
    settings.contact.damping_model = dem::DampingModel::restitution;
    settings.gravity = dem::Vector::Zero();
    settings.time_step = 5e-9;
    settings.skin = 3e-6;
    dem::Simulation simulation(std::move(particles), dem::Walls{}, settings);
    for (int step = 0; step < 4000; ++step)
      simulation.step();
    return simulation.particles().angular_velocity[1].norm() * r / 0.05;
  };
  EXPECT_LT(spin_after(0), 1e-12);
  EXPECT_GT(spin_after(1), 0.05);
}

TEST(ClassPairCoefficients, BadEntriesNameTheEntryAndWhatIsWrong)
{
  auto message_of = [](const std::string &text, int n_classes) {
    dem::ContactParameters contact;
    contact.class_pair_coefficients = text;
    try
      {
        contact.validate(n_classes);
      }
    catch (const base::InputError &error)
      {
        return std::string(error.what());
      }
    return std::string();
  };
  EXPECT_EQ(message_of("0 4: friction coefficient 0.3; 1 wall: normal stiffness 200", 5), "");
  EXPECT_NE(message_of("0 4 friction coefficient 0.3", 5).find("no ':'"), std::string::npos);
  EXPECT_NE(message_of("0 4: friction 0.3", 5).find("unknown key 'friction'"), std::string::npos);
  EXPECT_NE(message_of("0 5: friction coefficient 0.3", 5).find("Sample/Number of size classes"),
            std::string::npos);
  EXPECT_NE(message_of("0 x: friction coefficient 0.3", 5).find("'x'"), std::string::npos);
  EXPECT_NE(message_of("0 1: friction coefficient 20", 5).find("allowed range"), std::string::npos);
  EXPECT_NE(message_of("wall wall: friction coefficient 0.2", 5).find("wall with a wall"),
            std::string::npos);
  EXPECT_NE(message_of("0 1: friction coefficient 0.2x", 5).find("not a number"),
            std::string::npos);
}

TEST(HertzMindlin, StabilityLimitsTakeTheTangentStiffnessAtTheLargestOverlapAllowed)
{
  // A 10 um pair at the largest overlap a run allows (DEM/Maximum overlap,
  // 0.1 d_min): S_n = d f_n / d delta = 2 E* sqrt(R* delta), and the normal
  // spring's limit 2 sqrt(m* / S_n); on a wall R* = r, m* = m.
  dem::ContactParameters contact =
      hertz_settings(0.5, 0.5, dem::DashpotIntegration::implicit_update).contact;
  const double d = 10e-6, mass = density * M_PI / 6 * d * d * d, overlap = 0.1 * d;
  const auto limits = dem::time_step_limits(contact, d, density, 0.1);
  auto limit = [&](const std::string &name) {
    for (const auto &l : limits)
      if (l.name == name)
        return l.value;
    return double(NAN);
  };
  const double pair_stiffness = 2 * effective_young_modulus * std::sqrt(0.25 * d * overlap);
  const double wall_stiffness = 2 * effective_young_modulus * std::sqrt(0.5 * d * overlap);
  EXPECT_NEAR(limit("normal_spring_pair"), 2 * std::sqrt(0.5 * mass / pair_stiffness),
              1e-12 * limit("normal_spring_pair"));
  EXPECT_NEAR(limit("normal_spring_wall"), 2 * std::sqrt(mass / wall_stiffness),
              1e-12 * limit("normal_spring_wall"));
}

namespace
{
  struct ObliqueOutcome
  {
    double normal_restitution;     ///< -u_n(after) / u_n(before)
    double tangential_restitution; ///< -u_t(after) / u_t(before), spin included
    double spin;                   ///< |omega| r / v
  };

  constexpr double oblique_speed = 0.1;
  constexpr double oblique_diameter = 10e-6;

  /// The steps of @p steps_per_contact per Hertz's contact time of the
  /// normal approach of a 10 um sphere onto a wall at @p angle.
  double oblique_step(double angle, double steps_per_contact)
  {
    const double r = 0.5 * oblique_diameter, mass = density * 4.0 / 3.0 * M_PI * r * r * r;
    return hertz_impact(mass, r, oblique_speed * std::cos(angle)).contact_time / steps_per_contact;
  }

  /// Hertz-Mindlin for a 10 um sphere hitting a flat wall at 0.1 m/s,
  /// @p angle from the normal, integrated here (symplectic Euler) apart from
  /// the engine's code: f_n = max(0, 4/3 E* a delta - gamma_n u_n),
  /// a = sqrt(r delta); the history xi += u_t h, f_t = -k_t xi - gamma_t u_t
  /// with k_t = 8 G* a, capped at mu f_n, where xi = -f_t / k_t; the dashpots
  /// 2 sqrt(5/6) b sqrt(S m), S = 2 E* a and k_t.
  ObliqueOutcome hertz_wall_reference(double angle, double restitution, double steps)
  {
    const double r = 0.5 * oblique_diameter, m = density * 4.0 / 3.0 * M_PI * r * r * r;
    const double inverse_inertia = 1 / (0.4 * m * r * r);
    const double nu = poisson_ratio;
    const double shear_modulus = young_modulus / (2 * (1 + nu));
    const double effective_shear_modulus = shear_modulus / (2 * (2 - nu));
    const double b = dem::hertz_damping_for_restitution(restitution);
    const double mu = 0.5, h = oblique_step(angle, steps);
    const dem::Vector approach = oblique_speed * dem::Vector(std::cos(angle), 0, std::sin(angle));
    dem::Vector x(-r - 2 * approach.x() * h, 0, 0), v = approach, w = dem::Vector::Zero();
    dem::Vector xi = dem::Vector::Zero();
    const dem::Vector n(-1, 0, 0);
    bool touched = false;
    for (long step = 0; step < 100 * steps; ++step)
      {
        const double overlap = r + x.x();
        if (overlap <= 0)
          {
            if (touched)
              break;
            x += h * v;
            continue;
          }
        touched = true;
        const double lever = r - 0.5 * overlap;
        const dem::Vector u = v - (lever * w).cross(n);
        const double un = u.dot(n);
        const dem::Vector ut = u - un * n;
        const double a = std::sqrt(r * overlap);
        const double normal_tangent = 2 * effective_young_modulus * a;
        const double k_t = 8 * effective_shear_modulus * a;
        const double gamma_n = 2 * std::sqrt(5.0 / 6.0) * b * std::sqrt(normal_tangent * m);
        const double gamma_t = 2 * std::sqrt(5.0 / 6.0) * b * std::sqrt(k_t * m);
        const double fn = std::max(0.0, 2.0 / 3.0 * normal_tangent * overlap - gamma_n * un);
        xi += h * ut;
        dem::Vector ft = -k_t * xi - gamma_t * ut;
        if (ft.norm() > mu * fn)
          {
            ft *= mu * fn / ft.norm();
            xi = -ft / k_t;
          }
        v += h * (fn * n + ft) / m;
        w += h * lever * inverse_inertia * (-n.cross(ft));
        x += h * v;
      }
    const dem::Vector u = v - (r * w).cross(n);
    return {-u.dot(n) / approach.dot(n), -u.z() / approach.z(), w.norm() * r / oblique_speed};
  }

  ObliqueOutcome hertz_wall_engine(double angle, double restitution,
                                   dem::DashpotIntegration integration, double steps)
  {
    const double r = 0.5 * oblique_diameter;
    const dem::Vector approach = oblique_speed * dem::Vector(std::cos(angle), 0, std::sin(angle));
    dem::SimulationSettings settings = hertz_settings(restitution, 0.5, integration);
    settings.time_step = oblique_step(angle, steps);
    settings.skin = 0.3 * oblique_diameter;
    dem::ParticleSet particles;
    particles.add(dem::Vector(-r - 2.5 * approach.x() * settings.time_step, 0, 0), r, density);
    particles.velocity[0] = approach;
    dem::Walls walls;
    const dem::Vector n(-1, 0, 0);
    walls.planes.push_back({dem::Vector::Zero(), n});
    dem::Simulation simulation(std::move(particles), std::move(walls), settings);
    bool touched = false;
    for (int step = 0; step < 100 * steps; ++step)
      {
        simulation.step();
        const bool touching = simulation.contact_statistics().n_wall_contacts > 0;
        if (touched && !touching)
          break;
        touched = touched || touching;
      }
    const dem::Vector &v = simulation.particles().velocity[0];
    const dem::Vector &w = simulation.particles().angular_velocity[0];
    const dem::Vector u = v - (r * w).cross(n);
    return {-u.dot(n) / approach.dot(n), -u.z() / approach.z(), w.norm() * r / oblique_speed};
  }
} // namespace

TEST(HertzMindlin, AnObliqueImpactOnAWallFollowsAFineStepIntegrationOfTheLaw)
{
  // Sticking at 15 degrees (the tangential spring reverses the contact
  // point), sliding at 60, both regimes in between; the engine against the
  // law at 20,000 steps per contact: implicit dashpots at 200 steps,
  // explicit ones at 800 (their tangential restitution converges at first
  // order where the contact sticks: 0.040, 0.021, 0.010, 0.005 off at 100,
  // 200, 400, 800 steps for e = 0.8 at 15 degrees, the implicit ones 0.002).
  for (const double degrees : {15.0, 30.0, 45.0, 60.0})
    for (const double restitution : {0.3, 0.8})
      {
        const double angle = degrees * M_PI / 180;
        const ObliqueOutcome law = hertz_wall_reference(angle, restitution, 20000);
        for (const auto integration : both_integrations)
          {
            const ObliqueOutcome engine = hertz_wall_engine(
                angle, restitution, integration,
                integration == dem::DashpotIntegration::explicit_update ? 800 : 200);
            const std::string where =
                std::to_string(degrees) + " deg, e = " + std::to_string(restitution) +
                (integration == dem::DashpotIntegration::explicit_update ? ", explicit"
                                                                         : ", implicit");
            EXPECT_NEAR(engine.normal_restitution, law.normal_restitution, 0.01) << where;
            EXPECT_NEAR(engine.tangential_restitution, law.tangential_restitution, 0.01) << where;
            EXPECT_NEAR(engine.spin, law.spin, 0.01) << where;
          }
      }
}
