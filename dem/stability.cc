#include <base/input_error.h>
#include <dem/contact_law.h>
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

    /// The smallest class's pair and wall coefficients at @p overlap, with
    /// the tangent normal stiffness df_n/d(delta) in place of the secant one.
    struct SmallestContacts
    {
      ContactCoefficients pair;
      ContactCoefficients wall;
    };
    SmallestContacts smallest_contacts(const ContactParameters &contact, double diameter,
                                       double density, double overlap)
    {
      const ContactLaw law(contact, 1);
      const double mass = sphere_mass(diameter, density);
      return law.dispatch([&](auto law_) {
        using Law = decltype(law_);
        SmallestContacts result{
            Law::at(law.pair(0, 0), 0.5 * mass, {0.5 * diameter, 0.5 * diameter}, overlap),
            Law::at(law.wall(0), mass, {0.5 * diameter, 0.0}, overlap)};
        result.pair.normal_stiffness *= Law::tangent_stiffness_ratio;
        result.wall.normal_stiffness *= Law::tangent_stiffness_ratio;
        return result;
      });
    }
  } // namespace

  std::vector<TimeStepLimit> time_step_limits(const ContactParameters &contact,
                                              double smallest_diameter, double density,
                                              double largest_overlap_share)
  {
    const double mass = sphere_mass(smallest_diameter, density);
    const double pair_mass = 0.5 * mass;
    const SmallestContacts smallest = smallest_contacts(contact, smallest_diameter, density,
                                                        largest_overlap_share * smallest_diameter);
    const double k_n = smallest.pair.normal_stiffness;
    const double k_n_wall = smallest.wall.normal_stiffness;
    const double k_t = smallest.pair.tangential_stiffness;
    const bool explicit_dashpots =
        contact.dashpot_integration == DashpotIntegration::explicit_update;

    std::vector<TimeStepLimit> limits{
        {"normal_spring_pair", "normal spring of the smallest pair, 2 sqrt(m*/k_n)",
         2 * std::sqrt(pair_mass / k_n), true},
        {"normal_spring_wall", "normal spring of the smallest particle on a wall, 2 sqrt(m/k_n)",
         2 * std::sqrt(mass / k_n_wall), true},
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
    const double gamma_n = smallest.pair.normal_damping;
    const double gamma_t = smallest.pair.tangential_damping;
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
            throw base::InputError(text.str());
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
    if (contact.contact_model == ContactModel::hertz_mindlin)
      {
        // The undamped contact that reaches the overlap of the seed's rigidity
        // criterion: delta_max^(5/2) = 15 m* v^2 / (16 E* sqrt(R*)).
        const PairCoefficients pair = pair_coefficients(contact);
        const double deepest = 0.01 * smallest_diameter;
        auto steps = [&](double reduced_mass, double effective_radius) {
          const double v =
              std::sqrt(16 * pair.effective_young_modulus * std::sqrt(effective_radius) *
                        std::pow(deepest, 2.5) / (15 * reduced_mass));
          return hertz_contact_time(pair.effective_young_modulus, effective_radius, reduced_mass,
                                    v) /
                 time_step;
        };
        return {steps(0.5 * mass, 0.25 * smallest_diameter), steps(mass, 0.5 * smallest_diameter)};
      }
    auto steps = [&](double reduced_mass) {
      return M_PI * std::sqrt(reduced_mass / contact.normal_stiffness) / time_step;
    };
    return {steps(0.5 * mass), steps(mass)};
  }
} // namespace dem
