#include <dem/contact_law.h>
#include <dem/input_error.h>
#include <dem/stability.h>

#include <cmath>
#include <sstream>

namespace dem
{
  namespace
  {
    double sphere_mass(double diameter, double density)
    {
      return density * M_PI / 6 * std::pow(diameter, 3);
    }
  } // namespace

  std::vector<TimeStepLimit> time_step_limits(const ContactParameters &contact,
                                              double smallest_diameter, double density)
  {
    const double mass = sphere_mass(smallest_diameter, density);
    const double pair_mass = 0.5 * mass;
    const double k_n = contact.normal_stiffness;
    const double k_t = contact.tangential_stiffness;
    const ContactLaw law(contact);
    const bool explicit_dashpots =
        contact.dashpot_integration == DashpotIntegration::explicit_update;

    std::vector<TimeStepLimit> limits{
        {"normal_spring_pair", "normal spring of the smallest pair, 2 sqrt(m*/k_n)",
         2 * std::sqrt(pair_mass / k_n), true},
        {"normal_spring_wall", "normal spring of the smallest particle on a wall, 2 sqrt(m/k_n)",
         2 * std::sqrt(mass / k_n), true},
        {"tangential_spring_pair",
         "tangential spring of the smallest pair with rotation, 2 sqrt((2/7) m*/k_t)",
         2 * std::sqrt(2.0 / 7.0 * pair_mass / k_t), true},
        {"normal_spring_cluster_6",
         "normal springs of a packed cluster of the smallest class with 6 contacts, sqrt(m/k_n)",
         std::sqrt(mass / k_n), true, true, true},
        {"normal_spring_cluster_12",
         "normal springs of a packed cluster of the smallest class with 12 contacts, "
         "sqrt(m/(2 k_n))",
         std::sqrt(mass / (2 * k_n)), true, true, true},
        // As the normal springs' largest eigenvalue grows from 2 k_n/m for a
        // pair to z/3 of it in a cluster with z contacts, so, by the same
        // count, does the tangential one from 7 k_t/m (translation and
        // rotation together).
        {"tangential_spring_cluster_6",
         "tangential springs of a packed cluster of the smallest class with 6 contacts, "
         "2 sqrt(m/(14 k_t))",
         2 * std::sqrt(mass / (14 * k_t)), true, true, true},
        {"tangential_spring_cluster_12",
         "tangential springs of a packed cluster of the smallest class with 12 contacts, "
         "2 sqrt(m/(28 k_t))",
         2 * std::sqrt(mass / (28 * k_t)), true, true, true},
    };
    const double gamma_n = law.normal_damping_of(pair_mass);
    const double gamma_t = law.tangential_damping_of(pair_mass);
    limits.push_back(
        {"normal_dashpot_pair", "explicit normal dashpot of the smallest pair, 2 m*/gamma_n",
         gamma_n > 0 ? 2 * pair_mass / gamma_n : INFINITY, explicit_dashpots, explicit_dashpots});
    limits.push_back({"tangential_dashpot_pair",
                      "explicit tangential dashpot of the smallest pair, 2 (2/7) m*/gamma_t",
                      gamma_t > 0 ? 2 * (2.0 / 7.0) * pair_mass / gamma_t : INFINITY,
                      explicit_dashpots, explicit_dashpots});
    return limits;
  }

  std::vector<std::string> check_time_step(const std::vector<TimeStepLimit> &limits,
                                           double time_step, bool allow_unstable,
                                           bool allow_beyond_cluster_limits)
  {
    std::vector<std::string> warnings;
    for (const auto &limit : limits)
      {
        if (time_step <= limit.value || !limit.applies)
          continue;
        std::ostringstream text;
        text << "DEM/Time step = " << time_step << " s exceeds the " << limit.description << " = "
             << limit.value << " s (dt is " << time_step / limit.value << " of it)";
        if (limit.refuses && !allow_unstable && !(limit.cluster && allow_beyond_cluster_limits))
          {
            text << ". Remedies: a time step below " << limit.value << " s";
            if (limit.cluster)
              text << ", a smaller stiffness, or DEM/Allow time step beyond cluster limits = true "
                      "(the seed's own dt is beyond them: where the smallest grains pack, their "
                      "springs then turn unstable and the Coulomb cap bounds it as sliding noise)";
            else if (limit.name.find("dashpot") != std::string::npos)
              text << ", or DEM/Dashpot integration = implicit (stable for any dt)";
            else
              text << ", or a smaller stiffness (the speed-accuracy study measures what that "
                      "changes)";
            text << "; DEM/Allow unstable time step = true runs it anyway, to study the failure";
            throw InputError(text.str());
          }
        if (limit.refuses)
          text << (allow_unstable ? "; run as DEM/Allow unstable time step = true asks"
                                  : "; accepted by DEM/Allow time step beyond cluster limits");
        warnings.push_back(text.str());
      }
    return warnings;
  }

  ContactResolution steps_per_smallest_contact(const ContactParameters &contact,
                                               double smallest_diameter, double density,
                                               double time_step)
  {
    const double mass = sphere_mass(smallest_diameter, density);
    auto steps = [&](double reduced_mass) {
      return M_PI * std::sqrt(reduced_mass / contact.normal_stiffness) / time_step;
    };
    return {steps(0.5 * mass), steps(mass)};
  }
} // namespace dem
