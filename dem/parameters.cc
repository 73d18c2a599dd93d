#include <dem/parameters.h>

#include <sstream>

namespace dem
{
  namespace
  {
    std::string format(double value)
    {
      if (value == std::numeric_limits<double>::max())
        return "inf";
      std::ostringstream out;
      out << value;
      return out.str();
    }
  } // namespace

  bool Range::contains(double value) const
  {
    const bool above = lower_open ? value > lower : value >= lower;
    const bool below = upper_open ? value < upper : value <= upper;
    return above && below;
  }

  std::string Range::to_string() const
  {
    const bool unbounded = upper == std::numeric_limits<double>::max();
    return (lower_open ? "(" : "[") + format(lower) + ", " + format(upper) +
           (upper_open || unbounded ? ")" : "]");
  }

  void require_in_range(const std::string &key, double value, const Range &range)
  {
    if (!range.contains(value))
      throw InputError(key + " = " + format(value) + " is outside the allowed range " +
                       range.to_string());
  }

  void SampleParameters::validate() const
  {
    require_in_range("Sample/Number of particles", n_particles, n_particles_range);
    require_in_range("Sample/Size ratio", size_ratio, size_ratio_range);
    require_in_range("Sample/Minimum diameter", minimum_diameter, minimum_diameter_range);
    require_in_range("Sample/Number of size classes", n_size_classes, n_size_classes_range);
    require_in_range("Sample/Filling degree", filling_degree, filling_degree_range);
    require_in_range("Sample/Random seed", random_seed, random_seed_range);
    if (size_ratio > 1 && n_size_classes < 2)
      throw InputError("Sample/Number of size classes = 1 cannot hold Sample/Size ratio = " +
                       format(size_ratio) + ": use at least 2 classes, or a size ratio of 1");
  }

  void DrumParameters::validate() const
  {
    require_in_range("Drum/Diameter", diameter, diameter_range);
    require_in_range("Drum/Length", length, length_range);
    require_in_range("Drum/Length to diameter ratio", length_to_diameter_ratio,
                     length_to_diameter_ratio_range);
    require_in_range("Drum/Froude number", froude_number, froude_number_range);
    require_in_range("Drum/Rotations", rotations, rotations_range);
    require_in_range("Drum/Settling energy fraction", settling_energy_fraction,
                     settling_energy_fraction_range);
    require_in_range("Drum/Maximum settling time", maximum_settling_time,
                     maximum_settling_time_range);
  }

  void ObservableParameters::validate() const
  {
    require_in_range("Observables/Averaging start", averaging_start, averaging_start_range);
    require_in_range("Observables/Mixing cell size", mixing_cell_size, mixing_cell_size_range);
    require_in_range("Observables/Bin size", bin_size, bin_size_range);
    require_in_range("Observables/Surface fit share", surface_fit_share, surface_fit_share_range);
  }

  void ContactParameters::validate() const
  {
    require_in_range("DEM/Normal stiffness", normal_stiffness, stiffness_range);
    require_in_range("DEM/Tangential stiffness", tangential_stiffness, stiffness_range);
    require_in_range("DEM/Normal damping", normal_damping, damping_range);
    require_in_range("DEM/Tangential damping", tangential_damping, damping_range);
    require_in_range("DEM/Friction coefficient", friction_coefficient, friction_coefficient_range);
    require_in_range("DEM/Restitution coefficient", restitution_coefficient, restitution_range);
  }

  void SimulationParameters::validate() const
  {
    require_in_range("DEM/Time step", time_step, time_step_range);
    require_in_range("DEM/Density", density, density_range);
    require_in_range("DEM/Neighbour skin", neighbor_skin, neighbor_skin_range);
    require_in_range("DEM/Wall mesh segments", wall_mesh_segments, wall_mesh_segments_range);
    require_in_range("DEM/Maximum overlap", maximum_overlap, maximum_overlap_range);
    if (axial_boundary == AxialBoundary::periodic && !wall_mesh_file.empty())
      throw InputError("DEM/Axial boundary = periodic needs the generated drum shell: the file "
                       "of DEM/Wall mesh file has its own end caps; leave it empty");
    contact.validate();
  }
} // namespace dem
