#include <dem/contact_law.h>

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

  double damping_ratio_for_restitution(double e)
  {
    // e(zeta) falls monotonically from 1 at zeta = 0; bisect on it.
    double low = 0;
    double high = 1;
    while (clipped_restitution(high) > e)
      high *= 2;
    for (int iteration = 0; iteration < 200 && high - low > 1e-15 * high; ++iteration)
      {
        const double middle = 0.5 * (low + high);
        (clipped_restitution(middle) > e ? low : high) = middle;
      }
    return 0.5 * (low + high);
  }

  ContactLaw::ContactLaw(const ContactParameters &parameters)
      : normal_stiffness(parameters.normal_stiffness)
      , tangential_stiffness(parameters.tangential_stiffness)
      , friction_coefficient(parameters.friction_coefficient)
      , damping_model(parameters.damping_model)
      , normal_damping(parameters.normal_damping)
      , tangential_damping(parameters.tangential_damping)
      , damping_ratio(damping_ratio_for_restitution(parameters.restitution_coefficient))
      , tangential_to_normal_damping(parameters.normal_damping > 0
                                         ? parameters.tangential_damping / parameters.normal_damping
                                         : 1.0)
  {
  }
} // namespace dem
