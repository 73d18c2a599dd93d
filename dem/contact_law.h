#pragma once

#include <dem/parameters.h>

#include <cmath>
#include <cstdint>
#include <vector>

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

  /// Coefficient of restitution of a head-on Hertz-Mindlin collision with
  /// damping b (HertzMindlin): in units of the impact velocity v and of
  /// L = (m* v^2 / K)^(2/5), K = 4/3 E* sqrt(R*), the overlap obeys
  /// x'' = -x^(3/2) - sqrt(5) b x^(1/4) x', x(0) = 0, x'(0) = 1, whatever v:
  /// the restitution is the same at every impact velocity. No closed form:
  /// integrated (classical Runge-Kutta, 4,000 steps per contact) until the
  /// clipped force x^(3/2) + sqrt(5) b x^(1/4) x' reaches zero.
  double hertz_restitution(double b);

  /// The damping b at which hertz_restitution(b) = @p e, 0 < e <= 1.
  double hertz_damping_for_restitution(double e);

  /// The contact time of an undamped Hertz collision at impact velocity @p v,
  /// 2 I delta_max / v with delta_max = (15 m* v^2 / (16 E* sqrt(R*)))^(2/5)
  /// and I = int_0^1 (1 - x^(5/2))^(-1/2) dx = sqrt(pi) Gamma(7/5) / Gamma(9/10).
  double hertz_contact_time(double effective_young_modulus, double effective_radius,
                            double reduced_mass, double v);

  /// The coefficients of one pair of body types (size classes, or a class
  /// with the walls): what every contact between them shares. Which of them
  /// a law reads is the law's (LinearAbsolute, LinearRestitution, HertzMindlin).
  struct PairCoefficients
  {
    double normal_stiffness = 0;             ///< k_n [N/m] (linear)
    double tangential_stiffness = 0;         ///< k_t [N/m] (linear)
    double normal_damping = 0;               ///< gamma_n [N s/m] (linear, absolute)
    double tangential_damping = 0;           ///< gamma_t [N s/m] (linear, absolute)
    double damping_ratio = 0;                ///< zeta of the pair (linear, restitution)
    double tangential_to_normal_damping = 1; ///< gamma_t / gamma_n (linear, restitution)
    double friction_coefficient = 0;         ///< mu
    double effective_young_modulus = 0;      ///< E* [Pa] (Hertz-Mindlin)
    double effective_shear_modulus = 0;      ///< G* [Pa] (Hertz-Mindlin)
    double hertz_damping = 0;                ///< b (Hertz-Mindlin, hertz_restitution)
  };

  /// The radii of a contact's bodies, the second 0 for a wall; the laws that
  /// need the effective radius R* = r_1 r_2 / (r_1 + r_2) (r_1 on a wall) ask.
  struct ContactRadii
  {
    double first;
    double second;
    double effective() const { return second > 0 ? first * second / (first + second) : first; }
  };

  /// One contact's law at its present overlap, which every stage of a step
  /// (springs, dashpots, Coulomb cap, onset, energy) reads: the normal spring
  /// force is k_n delta (k_n the secant stiffness, constant for the linear
  /// law), the tangential one -k_t xi, the dashpots gamma_n and gamma_t, the
  /// Coulomb cap mu f_n.
  struct ContactCoefficients
  {
    double normal_stiffness;
    double tangential_stiffness;
    double normal_damping;
    double tangential_damping;
    double friction_coefficient;

    double normal_spring_force(double overlap) const { return normal_stiffness * overlap; }
  };

  /// The seed's law: linear springs, the same dashpots for every pair.
  struct LinearAbsolute
  {
    static constexpr bool closed_form_onset = true; ///< the exact onset (linear between contacts)
    static constexpr double normal_energy_share = 0.5; ///< E_n = share k_n delta^2
    /// d f_n / d delta over the secant k_n, which the stability limits take.
    static constexpr double tangent_stiffness_ratio = 1;

    [[gnu::always_inline]] static ContactCoefficients at(const PairCoefficients &pair,
                                                         double /*reduced_mass*/,
                                                         const ContactRadii & /*radii*/,
                                                         double /*overlap*/)
    {
      return {pair.normal_stiffness, pair.tangential_stiffness, pair.normal_damping,
              pair.tangential_damping, pair.friction_coefficient};
    }
  };

  /// Linear springs, gamma_n = 2 zeta sqrt(m* k_n) per contact: one
  /// restitution coefficient for every pair (LAMMPS' coeff_restitution),
  /// gamma_t scaled from gamma_n as the parameters scale them.
  struct LinearRestitution
  {
    static constexpr bool closed_form_onset = true;
    static constexpr double normal_energy_share = 0.5;
    static constexpr double tangent_stiffness_ratio = 1;

    [[gnu::always_inline]] static ContactCoefficients at(const PairCoefficients &pair,
                                                         double reduced_mass,
                                                         const ContactRadii & /*radii*/,
                                                         double /*overlap*/)
    {
      const double gamma_n =
          2.0 * pair.damping_ratio * std::sqrt(reduced_mass * pair.normal_stiffness);
      return {pair.normal_stiffness, pair.tangential_stiffness, gamma_n,
              pair.tangential_to_normal_damping * gamma_n, pair.friction_coefficient};
    }
  };

  /// Hertz's normal force with Mindlin's no-slip tangential stiffness
  /// (as LIGGGHTS' hertz/history and Lethe's hertz_mindlin_limit_overlap):
  /// with a = sqrt(R* delta), f_n = 4/3 E* a delta, the tangent stiffness
  /// S_n = 2 E* a, k_t = 8 G* a on the tangential history, and the dashpots
  /// gamma = 2 sqrt(5/6) b sqrt(S m*) for S = S_n and S = k_t, whose
  /// restitution is the same at every impact velocity (hertz_restitution, b
  /// set from the restitution coefficient by hertz_damping_for_restitution).
  struct HertzMindlin
  {
    /// The linear law's closed-form first step does not hold; a Hertz
    /// contact starts with no stiffness and no damping, which the step
    /// resolves as it grows.
    static constexpr bool closed_form_onset = false;
    static constexpr double normal_energy_share = 0.4;     ///< int f_n = 2/5 (4/3 E* a) delta^2
    static constexpr double tangent_stiffness_ratio = 1.5; ///< f_n ~ delta^(3/2)

    [[gnu::always_inline]] static ContactCoefficients
    at(const PairCoefficients &pair, double reduced_mass, const ContactRadii &radii, double overlap)
    {
      const double contact_radius = std::sqrt(radii.effective() * std::max(overlap, 0.0));
      const double normal_tangent = 2.0 * pair.effective_young_modulus * contact_radius;
      const double tangential = 8.0 * pair.effective_shear_modulus * contact_radius;
      constexpr double scale = 1.8257418583505538; // 2 sqrt(5/6)
      return {2.0 / 3.0 * normal_tangent, tangential,
              scale * pair.hertz_damping * std::sqrt(normal_tangent * reduced_mass),
              scale * pair.hertz_damping * std::sqrt(tangential * reduced_mass),
              pair.friction_coefficient};
    }
  };

  /// A law as the hot loops take it: the model's formulas, and whether the
  /// coefficients differ between pairs of classes (a run with
  /// DEM/Class pair coefficients), decided at compile time so that a run
  /// without them reads no class in its loops (their loads cost the implicit
  /// dashpot pass 6 %).
  template <typename Model, bool differ_by_class_pair>
  struct TabulatedLaw : Model
  {
    static constexpr bool class_pairs = differ_by_class_pair;
  };

  /// The contact law of a run: its model and the coefficients of every pair
  /// of body types, types 0 .. n_classes - 1 the size classes and n_classes
  /// the walls (as Lethe keeps its properties per pair of particle types).
  /// Built from ContactParameters: every pair gets the parameters' values,
  /// then each entry of ContactParameters::class_pair_coefficients replaces
  /// what it names.
  class ContactLaw
  {
  public:
    ContactLaw(const ContactParameters &parameters, int n_classes);

    ContactModel model() const { return contact_model; }
    DampingModel damping_model() const { return damping; }
    int n_classes() const { return classes; }

    /// The coefficients of a contact between classes @p a and @p b; without
    /// @p class_pairs (a run without class-pair entries) the one entry of all.
    template <bool class_pairs = true>
    [[gnu::always_inline]] const PairCoefficients &pair(std::int32_t a, std::int32_t b) const
    {
      if constexpr (class_pairs)
        return table[static_cast<std::size_t>(a) * (classes + 1) + b];
      else
        return common;
    }
    /// The coefficients of a contact of class @p a with a wall.
    template <bool class_pairs = true>
    [[gnu::always_inline]] const PairCoefficients &wall(std::int32_t a) const
    {
      return pair<class_pairs>(a, classes);
    }

    /// Calls @p work with the law type of this run, a TabulatedLaw of
    /// LinearAbsolute, LinearRestitution or HertzMindlin: the one run-time
    /// choice of the law, every formula inside resolved at compile time.
    template <typename Work>
    decltype(auto) dispatch(Work &&work) const
    {
      auto tabulated = [&](auto model) -> decltype(auto) {
        using Model = decltype(model);
        if (uniform)
          return work(TabulatedLaw<Model, false>{});
        return work(TabulatedLaw<Model, true>{});
      };
      if (contact_model == ContactModel::hertz_mindlin)
        return tabulated(HertzMindlin{});
      if (damping == DampingModel::restitution)
        return tabulated(LinearRestitution{});
      return tabulated(LinearAbsolute{});
    }

  private:
    ContactModel contact_model;
    DampingModel damping;
    int classes;
    bool uniform; ///< every pair the same
    /// Every pair's coefficients where they are the same, held in the law
    /// itself (one load less than through the table).
    PairCoefficients common;
    std::vector<PairCoefficients> table; ///< (classes + 1)^2, symmetric
  };

  /// The coefficients that ContactParameters give a pair of bodies of the
  /// same material (and the walls'), before any class-pair entry.
  PairCoefficients pair_coefficients(const ContactParameters &parameters);

} // namespace dem
