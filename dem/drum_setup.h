#pragma once

#include <dem/parameters.h>
#include <dem/particle_set.h>
#include <dem/walls.h>

#include <filesystem>
#include <random>
#include <vector>

namespace dem
{
  /// The discrete size distribution: classes equally spaced in d between
  /// d_min and alpha d_min, with number fractions proportional to d^-3, so
  /// that every class holds the same volume (the seed's eq. 4 in discrete
  /// form, as the reference scene of bench/dem_vs_liggghts.py builds it).
  ///
  /// In the continuous form a class is a bin of diameters: `diameter` is its
  /// largest, `lower_edge` its smallest (in the discrete form both are the
  /// class's diameter).
  struct SizeClasses
  {
    std::vector<double> diameter;
    std::vector<double> number_fraction;
    std::vector<std::int64_t> count; ///< particles per class, summing to N_p exactly
    std::vector<double> lower_edge;

    /// The diameter that stands for class @p k: its middle.
    double representative(std::size_t k) const { return 0.5 * (lower_edge[k] + diameter[k]); }
  };
  SizeClasses discrete_size_classes(const SampleParameters &sample);

  /// A sample's classes and every particle's diameter, by class.
  struct SampleSizes
  {
    SizeDistribution distribution;
    SizeClasses classes;
    std::vector<std::vector<double>> diameters;
  };

  /// The sizes of Sample/Size distribution. Discrete: discrete_size_classes,
  /// each particle at its class's diameter. Continuous: N_p diameters drawn
  /// from eq. 4 by inverting its distribution function,
  /// F(d) = (d_min^-2 - d^-2) / (d_min^-2 - d_max^-2), and binned into
  /// Sample/Number of size classes classes of equal width in d (each then
  /// holds the same expected volume); a class's number fraction is eq. 4's
  /// integral over it, its count the number drawn into it.
  SampleSizes sample_sizes(const SampleParameters &sample, std::mt19937_64 &random);

  /// The size distribution of a generated sample against the seed's eq. 4,
  /// P(d) = 2 d_max^2 d_min^2 / (d_max^2 - d_min^2) d^-3, one row per class:
  /// the sample's number fraction beside eq. 4's discrete form (d_k^-3,
  /// normalised), and the cumulative volume fraction up to and including the
  /// class beside that of eq. 4's discrete form ((k + 1) / n: every class holds
  /// the same volume) and of its continuous form ((d - d_min) / (d_max - d_min),
  /// the seed's Fig. 2, linear in d).
  struct SampleDistributionRow
  {
    double diameter;
    std::int64_t count;
    double number_fraction;
    double number_fraction_eq4;
    double cumulative_volume_fraction;
    double cumulative_volume_fraction_eq4;
    double cumulative_volume_fraction_continuous;
  };
  std::vector<SampleDistributionRow> sample_distribution(const SizeClasses &classes,
                                                         const ParticleSet &particles);

  /// Writes sample_distribution's rows as CSV (header line with units), atomically.
  void write_sample_distribution(const std::filesystem::path &file,
                                 const std::vector<SampleDistributionRow> &rows);

  /// The drum's size and motion.
  struct DrumGeometry
  {
    double diameter;         ///< d_c [m]
    double length;           ///< 2L [m]
    double angular_velocity; ///< Omega = sqrt(Fr g / d_c) [rad/s]
    double period;           ///< 2 pi / Omega [s]
  };

  /// d_c from the filling when Drum/Diameter is 0: the bed's bulk volume
  /// V_solid / 0.6 is the filling degree times the drum volume
  /// pi d_c^2/4 * 2L, with 2L = (Drum/Length to diameter ratio) d_c unless
  /// Drum/Length is given. V_solid is the sample's expected solid volume in
  /// the form of Sample/Size distribution: sum_k N_k pi d_k^3 / 6 of the
  /// discrete classes, or N_p pi <d^3> / 6 with eq. 4's
  /// <d^3> = 2 d_max^2 d_min^2 (d_max - d_min) / (d_max^2 - d_min^2) (about
  /// twice the five-class discrete form's at alpha = 5, whose smallest class
  /// holds 84 % of the particles at d_min exactly). Omega from
  /// Fr = Omega^2 d_c / g.
  DrumGeometry drum_geometry(const SampleParameters &sample, const DrumParameters &drum);

  /// Places the sample at rest inside the drum, mixed: the drum is cut into
  /// cubic cells slightly larger than d_max, taken from the bottom up; a cell
  /// holds m^3 particles of one class on a sub-grid, m = floor(cell / d), and
  /// the particles, in random order, fill the next free slot of their kind
  /// (discrete: their class; continuous: all particles with the same m),
  /// so the classes are mixed on the scale of a cell. No sphere comes closer
  /// than 1 % of its diameter to the shell, whose flat facets lie at
  /// @p shell_inner_radius from the axis (wall_inner_radius). Throws
  /// InputError when the drum cannot hold them.
  ParticleSet fill_drum(const SampleSizes &sizes, const DrumGeometry &geometry,
                        double shell_inner_radius, double density, std::mt19937_64 &random);

  /// The particles of Sample/Start state, the LAMMPS data file @p file, for
  /// a drum of @p walls: each in the size class of its diameter (which atom
  /// type k + 1 must name), with the file's velocities and spins, in the
  /// order of cells of d_max (sort_spatially), as the filled bed is. Throws
  /// InputError naming the file and the line of the first atom the case
  /// cannot take: an atom count other than @p sizes' N_p, a type beyond its
  /// classes, a diameter not among them (discrete: a class's diameter to
  /// 1e-6 of it; continuous: within [d_min, d_max]), a density other than
  /// @p density, or a sphere that reaches through the shell or a lateral
  /// wall by more than @p overlap_tolerance [m] (periodic: a centre beyond
  /// the period, @p periodic_length; 0 for walls).
  ParticleSet start_state_particles(const std::filesystem::path &file, const SampleSizes &sizes,
                                    const Walls &walls, double periodic_length, double density,
                                    double overlap_tolerance);

  /// The drum's walls: the shell (triangles, or an exact cylinder) and two
  /// flat lateral walls at y = -+L, or the STL file's drum as it is, whose
  /// size then replaces that of @p geometry (at the same Froude number).
  Walls drum_walls(DrumGeometry &geometry, const SimulationParameters &simulation);

  /// The distance from the axis to the nearest point of the shell: the
  /// cylinder's radius, or that of the planes of the mesh's shell facets
  /// (R cos(pi/n) for a generated shell of n segments).
  double wall_inner_radius(const Walls &walls);
} // namespace dem
