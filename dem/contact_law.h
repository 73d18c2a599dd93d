#pragma once

#include <dem/parameters.h>

#include <cmath>

namespace dem
{
  /// Coefficient of restitution of a head-on collision under a linear
  /// spring-dashpot law with damping ratio zeta = gamma / (2 sqrt(m* k)),
  /// when the contact ends as the clipped force k delta + gamma d(delta)/dt
  /// reaches zero (Schwager & Poeschel, Granular Matter 9 (2007) 465).
  ///
  /// With time in units of 1/omega_0 the overlap obeys x'' + 2 zeta x' + x = 0,
  /// x(0) = 0, x'(0) = 1; the force x + 2 zeta x' first vanishes at t_e with
  /// tan(omega t_e) = 2 zeta omega / (2 zeta^2 - 1) (omega = sqrt(1 - zeta^2);
  /// tanh and sqrt(zeta^2 - 1) above critical damping), and there the
  /// velocity is -exp(-zeta t_e), so e = exp(-zeta t_e) for every zeta.
  double clipped_restitution(double zeta);

  /// The damping ratio zeta at which clipped_restitution(zeta) = @p e, 0 < e <= 1.
  double damping_ratio_for_restitution(double e);

  /// The seed's contact law, fixed for a run: a linear spring-dashpot normal
  /// force clipped at zero (never attractive) and a tangential spring on the
  /// accumulated tangential displacement plus a dashpot, capped by Coulomb.
  ///
  /// The damping coefficients are either the same for every pair (the seed's
  /// absolute dashpot) or set per pair from its reduced mass so that every
  /// pair has one restitution coefficient (LAMMPS' coeff_restitution).
  struct ContactLaw
  {
    double normal_stiffness;
    double tangential_stiffness;
    double friction_coefficient;
    DampingModel damping_model;
    double normal_damping;     ///< gamma_n [N s/m] (absolute model)
    double tangential_damping; ///< gamma_t [N s/m] (absolute model)
    double damping_ratio;      ///< zeta of every pair (restitution model)

    explicit ContactLaw(const ContactParameters &parameters);

    /// gamma_n of a pair with reduced mass @p reduced_mass.
    double normal_damping_of(double reduced_mass) const
    {
      return damping_model == DampingModel::absolute
                 ? normal_damping
                 : 2.0 * damping_ratio * std::sqrt(reduced_mass * normal_stiffness);
    }

    /// gamma_t of a pair: the absolute value, or in the restitution model the
    /// pair's gamma_n scaled as the parameters scale gamma_t to gamma_n.
    double tangential_damping_of(double reduced_mass) const
    {
      return damping_model == DampingModel::absolute
                 ? tangential_damping
                 : tangential_to_normal_damping * normal_damping_of(reduced_mass);
    }

  private:
    double tangential_to_normal_damping;
  };
} // namespace dem
