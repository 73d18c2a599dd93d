#include <dem/parameters.h>

#include <base/input_error.h>
#include <base/range.h>

#include <cctype>

#include <sstream>

namespace dem
{
  void SampleParameters::validate() const
  {
    base::require_in_range("Sample/Number of particles", n_particles, n_particles_range);
    base::require_in_range("Sample/Size ratio", size_ratio, size_ratio_range);
    base::require_in_range("Sample/Minimum diameter", minimum_diameter, minimum_diameter_range);
    base::require_in_range("Sample/Number of size classes", n_size_classes, n_size_classes_range);
    base::require_in_range("Sample/Filling degree", filling_degree, filling_degree_range);
    base::require_in_range("Sample/Random seed", random_seed, random_seed_range);
    if (size_ratio > 1 && n_size_classes < 2)
      throw base::InputError("Sample/Number of size classes = 1 cannot hold Sample/Size ratio = " +
                             base::format_number(size_ratio) +
                             ": use at least 2 classes, or a size ratio of 1");
  }

  void DrumParameters::validate() const
  {
    base::require_in_range("Drum/Diameter", diameter, diameter_range);
    base::require_in_range("Drum/Length", length, length_range);
    base::require_in_range("Drum/Length to diameter ratio", length_to_diameter_ratio,
                           length_to_diameter_ratio_range);
    base::require_in_range("Drum/Froude number", froude_number, froude_number_range);
    base::require_in_range("Drum/Rotations", rotations, rotations_range);
    base::require_in_range("Drum/Settling energy fraction", settling_energy_fraction,
                           settling_energy_fraction_range);
    base::require_in_range("Drum/Maximum settling time", maximum_settling_time,
                           maximum_settling_time_range);
  }

  void ObservableParameters::validate() const
  {
    base::require_in_range("Observables/Averaging start", averaging_start, averaging_start_range);
    base::require_in_range("Observables/Mixing cell size", mixing_cell_size,
                           mixing_cell_size_range);
    base::require_in_range("Observables/Bin size", bin_size, bin_size_range);
    base::require_in_range("Observables/Surface fit share", surface_fit_share,
                           surface_fit_share_range);
  }

  namespace
  {
    /// The parameters that a class-pair entry may set: key, member, range.
    struct ContactKey
    {
      const char *key;
      double ContactParameters::*member;
      const base::Range *range;
    };
    const ContactKey contact_keys[] = {
        {"normal stiffness", &ContactParameters::normal_stiffness,
         &ContactParameters::stiffness_range},
        {"tangential stiffness", &ContactParameters::tangential_stiffness,
         &ContactParameters::stiffness_range},
        {"normal damping", &ContactParameters::normal_damping, &ContactParameters::damping_range},
        {"tangential damping", &ContactParameters::tangential_damping,
         &ContactParameters::damping_range},
        {"friction coefficient", &ContactParameters::friction_coefficient,
         &ContactParameters::friction_coefficient_range},
        {"restitution coefficient", &ContactParameters::restitution_coefficient,
         &ContactParameters::restitution_range},
        {"young's modulus", &ContactParameters::young_modulus,
         &ContactParameters::young_modulus_range},
        {"poisson's ratio", &ContactParameters::poisson_ratio,
         &ContactParameters::poisson_ratio_range},
    };

    const ContactKey *find_contact_key(const std::string &key)
    {
      for (const ContactKey &candidate : contact_keys)
        if (key == candidate.key)
          return &candidate;
      return nullptr;
    }
  } // namespace

  std::vector<std::string> contact_parameter_keys()
  {
    std::vector<std::string> keys;
    for (const ContactKey &candidate : contact_keys)
      keys.emplace_back(candidate.key);
    return keys;
  }

  void ContactParameters::set(const std::string &key, double value)
  {
    const ContactKey *found = find_contact_key(key);
    if (!found)
      throw base::InputError("DEM/Class pair coefficients: unknown key '" + key + "'");
    this->*(found->member) = value;
  }

  void ContactParameters::validate(int n_classes) const
  {
    base::require_in_range("DEM/Normal stiffness", normal_stiffness, stiffness_range);
    base::require_in_range("DEM/Tangential stiffness", tangential_stiffness, stiffness_range);
    base::require_in_range("DEM/Normal damping", normal_damping, damping_range);
    base::require_in_range("DEM/Tangential damping", tangential_damping, damping_range);
    base::require_in_range("DEM/Friction coefficient", friction_coefficient,
                           friction_coefficient_range);
    base::require_in_range("DEM/Restitution coefficient", restitution_coefficient,
                           restitution_range);
    base::require_in_range("DEM/Young's modulus", young_modulus, young_modulus_range);
    base::require_in_range("DEM/Poisson's ratio", poisson_ratio, poisson_ratio_range);
    for (const ClassPairEntry &entry : parse_class_pairs(class_pair_coefficients))
      {
        const std::string where =
            "DEM/Class pair coefficients, entry '" + std::to_string(entry.first) + " " +
            (entry.second == ClassPairEntry::wall ? std::string("wall")
                                                  : std::to_string(entry.second)) +
            ": " + entry.key + "'";
        if (n_classes > 0 && (entry.first >= n_classes || entry.second >= n_classes))
          throw base::InputError(where + " names a size class beyond the case's " +
                                 std::to_string(n_classes) +
                                 " (Sample/Number of size classes; classes count from 0)");
        base::require_in_range(where, entry.value, *find_contact_key(entry.key)->range);
      }
  }

  std::vector<ClassPairEntry> parse_class_pairs(const std::string &text)
  {
    std::vector<ClassPairEntry> entries;
    std::istringstream all(text);
    std::string item;
    while (std::getline(all, item, ';'))
      {
        if (item.find_first_not_of(" \t") == std::string::npos)
          continue;
        const std::string shown = "DEM/Class pair coefficients: entry '" + item + "'";
        const auto colon = item.find(':');
        if (colon == std::string::npos)
          throw base::InputError(shown + " has no ':' (write 'A B: key value, key value', A and B "
                                         "size classes from 0 or 'wall')");
        std::istringstream classes(item.substr(0, colon));
        std::string first, second, extra;
        if (!(classes >> first >> second) || (classes >> extra))
          throw base::InputError(shown + ": before ':' two size classes (from 0) or a class and "
                                         "'wall'");
        auto class_of = [&](const std::string &word) {
          if (word == "wall")
            return int(ClassPairEntry::wall);
          std::size_t used = 0;
          int value = -1;
          try
            {
              value = std::stoi(word, &used);
            }
          catch (const std::exception &)
            {
            }
          if (used != word.size() || value < 0)
            throw base::InputError(shown + ": '" + word +
                                   "' is neither a size class (0, 1, ...) nor 'wall'");
          return value;
        };
        int a = class_of(first), b = class_of(second);
        if (a == ClassPairEntry::wall)
          std::swap(a, b);
        if (a == ClassPairEntry::wall)
          throw base::InputError(shown + ": a wall with a wall has no contacts");
        std::istringstream settings(item.substr(colon + 1));
        std::string setting;
        while (std::getline(settings, setting, ','))
          {
            const auto last = setting.find_last_not_of(" \t");
            const auto value_start = setting.find_last_of(" \t", last);
            const auto key_start = setting.find_first_not_of(" \t");
            if (last == std::string::npos || value_start == std::string::npos ||
                value_start < key_start)
              throw base::InputError(shown + ": '" + setting + "' is not 'key value'");
            std::string key = setting.substr(key_start, value_start - key_start);
            key.erase(key.find_last_not_of(" \t") + 1);
            for (char &c : key)
              c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
            if (!find_contact_key(key))
              {
                std::string allowed;
                for (const ContactKey &candidate : contact_keys)
                  allowed += std::string(allowed.empty() ? "" : ", ") + candidate.key;
                throw base::InputError(shown + ": unknown key '" + key + "' (allowed: " + allowed +
                                       ")");
              }
            const std::string number = setting.substr(value_start + 1, last - value_start);
            std::size_t used = 0;
            double value = 0;
            try
              {
                value = std::stod(number, &used);
              }
            catch (const std::exception &)
              {
              }
            if (used != number.size())
              throw base::InputError(shown + ": '" + number + "' is not a number");
            entries.push_back({a, b, key, value});
          }
      }
    return entries;
  }

  void SimulationParameters::validate() const
  {
    base::require_in_range("DEM/Time step", time_step, time_step_range);
    base::require_in_range("DEM/Density", density, density_range);
    base::require_in_range("DEM/Neighbour skin", neighbor_skin, neighbor_skin_range);
    base::require_in_range("DEM/Wall mesh segments", wall_mesh_segments, wall_mesh_segments_range);
    base::require_in_range("DEM/Maximum overlap", maximum_overlap, maximum_overlap_range);
    if (axial_boundary == AxialBoundary::periodic && !wall_mesh_file.empty())
      throw base::InputError(
          "DEM/Axial boundary = periodic needs the generated drum shell: the file "
          "of DEM/Wall mesh file has its own end caps; leave it empty");
    contact.validate();
  }
} // namespace dem
