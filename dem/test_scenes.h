#pragma once

#include <dem/simulation.h>

#include <array>
#include <cstdint>

namespace dem
{
  /// Small scenes with known answers, shared by the physics tests and the
  /// accuracy benchmark (bench/dem_accuracy), so both measure the same thing.

  struct HeadOnCollision
  {
    double restitution;    ///< separation speed after / approach speed before
    bool never_attractive; ///< the separation speed never fell during the contact
    int steps_in_contact;
  };

  /// Two spheres of the seed's smallest class (10 um, k_n = 100 N/m) meet
  /// head-on at 0.05 m/s with damping ratio @p zeta, at @p steps_per_contact
  /// steps per contact time t_c = pi sqrt(m*/k_n). The contact begins a share
  /// @p onset_phase of a step before the first force evaluation that sees it.
  HeadOnCollision simulate_head_on_collision(DashpotIntegration integration, double zeta,
                                             double steps_per_contact, double onset_phase = 0.5);

  /// An impact of a sphere on another or on a flat wall, with the seed's law
  /// (k_n = 100 N/m, k_t = 80 N/m, mu = 0.5, rho = 3500 kg/m^3) at 0.05 m/s.
  struct Impact
  {
    double first_diameter = 10e-6;  ///< [m]
    double second_diameter = 10e-6; ///< [m]; 0: a flat wall
    /// zeta = gamma_n / (2 sqrt(m* k_n)) of this pair (m* = m for a wall);
    /// gamma_t = gamma_n, as in the seed.
    double damping_ratio = 0.234;
    double angle = 0; ///< between the approach velocity and the line of centres [rad]
    /// Steps per contact time t_c = pi sqrt(m*/k_n) of this pair.
    double steps_per_contact = 200;
    /// The share of a step by which the contact begins before the first
    /// force evaluation that sees it.
    double onset_phase = 0.5;
  };

  /// One of the seed's pairs at alpha = 5 as an impact: its diameters, the
  /// damping ratio that the seed's constant gamma gives it, and the steps per
  /// contact that one time step gives it relative to the 10-10 um pair,
  /// sqrt(m* / m*(10-10 um)).
  struct SeedPair
  {
    const char *name;
    double first_diameter;
    double second_diameter; ///< 0: a flat wall
    double damping_ratio;
    double steps_ratio;

    /// Its impact at @p degrees from the line of centres (the other fields
    /// Impact's defaults).
    Impact impact_at(double degrees) const;
  };

  /// 10-10 um (zeta 2.61), 10-50 um and 10 um on a wall (1.85), 50-50 um (0.234).
  const std::array<SeedPair, 4> &seed_pairs();

  /// The rebound, measured along the line of centres n and the tangent t of
  /// the approach (t the direction of the approach velocity's part normal to n).
  struct ImpactOutcome
  {
    /// -u_n(after) / u_n(before), u the velocity of the first sphere's contact
    /// point relative to the second's (or to the wall).
    double normal_restitution;
    /// -u_t(after) / u_t(before), u_t = u . t, spin included.
    double tangential_restitution;
    /// |omega| r / v of the first sphere after the impact, v the approach speed.
    double spin;
  };

  /// The law's constants of the impacts, shared with the tests' reference
  /// integration.
  namespace impact_law
  {
    constexpr double density = 3500;
    constexpr double normal_stiffness = 100;
    constexpr double tangential_stiffness = 80;
    constexpr double friction_coefficient = 0.5;
    constexpr double speed = 0.05;
  } // namespace impact_law

  /// The engine's outcome of @p impact.
  ImpactOutcome simulate_impact(DashpotIntegration integration, const Impact &impact);

  /// 27 polydisperse spheres (d_min, 1.5 d_min, 2 d_min) in a closed box with
  /// random velocities of up to 0.2 m/s, under gravity, without damping or
  /// friction, at @p steps_per_contact steps per contact time of the
  /// smallest pair: the total energy is a conserved quantity.
  Simulation frictionless_box(std::uint64_t seed, double steps_per_contact);

  /// The same box with friction: the tangential springs (k_t = 0.8 k_n) store
  /// and return energy, and without damping only sliding at the Coulomb cap
  /// can lower the total.
  Simulation undamped_box(std::uint64_t seed, double steps_per_contact,
                          double friction_coefficient, DashpotIntegration integration);
} // namespace dem
