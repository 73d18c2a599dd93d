#include <dem/contact_law.h>

#include <algorithm>

namespace dem
{
  double clipped_restitution(double zeta)
  {
    double end_time;
    if (zeta < 1)
      {
        const double omega = std::sqrt(1 - zeta * zeta);
        end_time = std::atan2(2 * zeta * omega, 2 * zeta * zeta - 1) / omega;
      }
    else if (zeta == 1)
      end_time = 2;
    else
      {
        const double omega = std::sqrt(zeta * zeta - 1);
        end_time = std::atanh(2 * zeta * omega / (2 * zeta * zeta - 1)) / omega;
      }
    return std::exp(-zeta * end_time);
  }

  namespace
  {
    /// The damping at which @p restitution, which falls monotonically from
    /// 1 at no damping, reaches @p e: the bracket doubled from [0, 1] until
    /// it holds it, then bisected.
    template <typename Restitution>
    double damping_for(Restitution &&restitution, double e, int iterations, double tolerance)
    {
      double low = 0;
      double high = 1;
      while (restitution(high) > e)
        high *= 2;
      for (int iteration = 0; iteration < iterations && high - low > tolerance * high; ++iteration)
        {
          const double middle = 0.5 * (low + high);
          (restitution(middle) > e ? low : high) = middle;
        }
      return 0.5 * (low + high);
    }
  } // namespace

  double damping_ratio_for_restitution(double e)
  {
    return damping_for(clipped_restitution, e, 200, 1e-15);
  }

  double hertz_restitution(double b)
  {
    // x'' = -x^(3/2) - sqrt(5) b x^(1/4) x', x(0) = 0, x'(0) = 1 (time in
    // units of L / v): the undamped contact lasts 2 * 1.4716 of them, a
    // damped one less, an overdamped one's force ends sooner still.
    const double c = std::sqrt(5.0) * b;
    auto force = [c](double x, double u) {
      if (x <= 0)
        return 0.0;
      const double root = std::sqrt(x);
      return root * (x + c * u / std::sqrt(root)); // x^(3/2) + c x^(1/4) u
    };
    auto acceleration = [&](double x, double u) { return -force(x, u); };
    const double h = 2.9432 / 4000;
    double x = 0, u = 1;
    for (int step = 0; step < 4000000; ++step)
      {
        const double k1x = u, k1u = acceleration(x, u);
        const double k2x = u + 0.5 * h * k1u, k2u = acceleration(x + 0.5 * h * k1x, k2x);
        const double k3x = u + 0.5 * h * k2u, k3u = acceleration(x + 0.5 * h * k2x, k3x);
        const double k4x = u + h * k3u, k4u = acceleration(x + h * k3x, k4x);
        const double next_x = x + h / 6 * (k1x + 2 * k2x + 2 * k3x + k4x);
        const double next_u = u + h / 6 * (k1u + 2 * k2u + 2 * k3u + k4u);
        if (next_x <= 0 || (step > 0 && force(next_x, next_u) <= 0))
          {
            // The end lies within this step: interpolate the velocity
            // linearly in the force (or the overlap) that crosses zero.
            const double before = step > 0 ? force(x, u) : x;
            const double after = next_x <= 0 ? next_x : force(next_x, next_u);
            const double share = before > after ? before / (before - after) : 1.0;
            return -(u + share * (next_u - u));
          }
        x = next_x;
        u = next_u;
      }
    return 0; // overdamped beyond any use: the overlap never comes back
  }

  double hertz_damping_for_restitution(double e)
  {
    // Each trial integrates a contact: fewer halvings than the closed form's.
    return damping_for(hertz_restitution, e, 60, 1e-12);
  }

  double hertz_contact_time(double effective_young_modulus, double effective_radius,
                            double reduced_mass, double v)
  {
    const double integral = std::sqrt(M_PI) * std::tgamma(1.4) / std::tgamma(0.9);
    const double deepest =
        std::pow(15.0 * reduced_mass * v * v /
                     (16.0 * effective_young_modulus * std::sqrt(effective_radius)),
                 0.4);
    return 2 * integral * deepest / v;
  }

  PairCoefficients pair_coefficients(const ContactParameters &parameters)
  {
    PairCoefficients pair;
    pair.normal_stiffness = parameters.normal_stiffness;
    pair.tangential_stiffness = parameters.tangential_stiffness;
    pair.normal_damping = parameters.normal_damping;
    pair.tangential_damping = parameters.tangential_damping;
    pair.friction_coefficient = parameters.friction_coefficient;
    if (parameters.damping_model == DampingModel::restitution)
      {
        pair.damping_ratio = damping_ratio_for_restitution(parameters.restitution_coefficient);
        pair.tangential_to_normal_damping =
            parameters.normal_damping > 0
                ? parameters.tangential_damping / parameters.normal_damping
                : 1.0;
      }
    if (parameters.contact_model == ContactModel::hertz_mindlin)
      {
        // Two bodies of one material: 1/E* = 2 (1 - nu^2) / E and
        // 1/G* = 2 (2 - nu) / G with G = E / (2 (1 + nu)).
        const double nu = parameters.poisson_ratio;
        const double shear_modulus = parameters.young_modulus / (2 * (1 + nu));
        pair.effective_young_modulus = parameters.young_modulus / (2 * (1 - nu * nu));
        pair.effective_shear_modulus = shear_modulus / (2 * (2 - nu));
        pair.hertz_damping = hertz_damping_for_restitution(parameters.restitution_coefficient);
      }
    return pair;
  }

  ContactLaw::ContactLaw(const ContactParameters &parameters, int n_classes)
      : contact_model(parameters.contact_model)
      , damping(parameters.damping_model)
      , classes(std::max(n_classes, 1))
      , uniform(parameters.class_pair_coefficients.find_first_not_of(" \t;") == std::string::npos)
      , common(pair_coefficients(parameters))
  {
    const std::size_t n_types = static_cast<std::size_t>(classes) + 1;
    // Each pair of types starts from the parameters and takes its entries
    // in order, then derives its coefficients once.
    std::vector<ContactParameters> own(n_types * n_types, parameters);
    for (const ClassPairEntry &entry : parse_class_pairs(parameters.class_pair_coefficients))
      {
        const std::size_t a = static_cast<std::size_t>(entry.first);
        const std::size_t b =
            entry.second == ClassPairEntry::wall ? n_types - 1 : std::size_t(entry.second);
        if (a >= n_types - 1 || (entry.second != ClassPairEntry::wall && b >= n_types - 1))
          continue; // a class this run has no particles of
        own[a * n_types + b].set(entry.key, entry.value);
        if (a != b)
          own[b * n_types + a].set(entry.key, entry.value);
      }
    table.reserve(own.size());
    for (const ContactParameters &pair : own)
      table.push_back(uniform ? common : pair_coefficients(pair));
  }
} // namespace dem
