#pragma once

#include <dem/simulation.h>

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

  /// 27 polydisperse spheres (d_min, 1.5 d_min, 2 d_min) in a closed box with
  /// random velocities of up to 0.2 m/s, under gravity, without damping or
  /// friction, at @p steps_per_contact steps per contact time of the
  /// smallest pair: the total energy is a conserved quantity.
  Simulation frictionless_box(std::uint64_t seed, double steps_per_contact);
} // namespace dem
