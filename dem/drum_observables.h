#pragma once

#include <base/hdf5_file.h>
#include <dem/drum_setup.h>
#include <dem/parameters.h>
#include <dem/simulation.h>

#include <array>
#include <filesystem>
#include <string>
#include <vector>

namespace dem
{
  /// The seed's observables at one output time (docs/output_format.md, "The
  /// seed's observables", has the definitions and our reading of the zones).
  /// Shares are of all particles; NaN where an observable is undefined (no
  /// free surface yet).
  struct ObservableRow
  {
    std::int64_t step = 0;
    double time = 0;                  ///< [s]
    double rotations = 0;             ///< N_r
    double beta_from_vertical = 0;    ///< dynamic slope angle from the Z axis [deg], as the seed
    double beta_from_horizontal = 0;  ///< the same from the X axis [deg]
    double surface_rms_deviation = 0; ///< free surface from its line, fitted part [d_max]
    double surface_largest_deviation = 0; ///< the same, largest over the whole surface [d_max]
    double active_share = 0;              ///< n+: moving down-slope along the surface
    double passive_share = 0;             ///< n-: the others
    std::array<double, 3> axial_share{};  ///< n^a in zones A, B, C (one slab of each)
    double radial_share = 0;              ///< n^r in zone D
    double lacey_index = 0;               ///< 0 segregated, 1 random mixture
    double relative_standard_deviation = 0;
    double danckwerts_intensity = 0;     ///< 1 segregated, 0 perfectly mixed
    double mixing_cell_size = 0;         ///< side of the mixing cells [m]
    double mixing_cell_particles = 0;    ///< mean particles per sampled mixing cell
    double radial_segregation_index = 0; ///< (<rho>_large - <rho>_small) / <rho>, rho to centroid
    double centroid_x = 0;               ///< the bed's centroid in X-Z [m]
    double centroid_z = 0;
  };

  /// One column of the observables' time series: its header in
  /// observables.csv, its key in summary.json (nullptr: not there), and its
  /// value in a row. observable_columns() is the one list of them, which the
  /// CSV file, the checkpoint, the window averages and the JSON all follow.
  struct ObservableColumn
  {
    const char *header;
    const char *json_key;
    double (*get)(const ObservableRow &);
    void (*set)(ObservableRow &, double);
  };
  const std::vector<ObservableColumn> &observable_columns();

  /// Time averages over the averaging window, per size class.
  struct ClassForces
  {
    double diameter;
    // Mean and standard deviation (over particles and samples) of the contact
    // force on a particle [N]: f_x, f_z, f_r = f_x cos(theta) + f_z sin(theta)
    // with theta the particle's polar angle about the axis, and f_y on the left
    // (y < 0) and right (y > 0) halves.
    std::array<double, 5> mean;
    std::array<double, 5> deviation;
    std::int64_t samples;
  };

  /// The seed's observables of a turning drum, sampled at the output times:
  /// a time series (ObservableRow), the trajectories of tracked particles,
  /// and time averages over N_r >= Observables/Averaging start of the
  /// velocity fields in the X-Z and Y-Z planes, of the forces per size class
  /// and of the stress profiles sigma_yy(y/L) and sigma_rr(r/R_c).
  ///
  /// Stress is positive in compression: per particle the virial
  /// W_i = sum over its contacts c of (x_i - x_c) (x) f_c, f_c the force on
  /// i, which summed over a pair's two particles gives l (x) f with l the
  /// branch vector from j to i; a bin's stress is the sum of W_i over the
  /// particles whose centre is in it, over their volume divided by the bed's
  /// bulk solid fraction 0.6.
  class DrumObservables
  {
  public:
    DrumObservables(const DrumGeometry &geometry, const SizeClasses &classes,
                    const ObservableParameters &parameters, double rotations);

    /// At the start of the rotation: picks the tracked particles (the
    /// smallest and the largest class, nearest to four points around the
    /// bed's centroid) and fixes zone D's radius so that it holds half of them.
    void begin_turning(const ParticleSet &particles);

    /// One sample at N_r = @p rotations, from the last step, whose contact
    /// forces the simulation must have recorded.
    const ObservableRow &sample(const Simulation &simulation, double rotations);

    /// One sample of particles that no Simulation holds (a run imported from
    /// dumps), @p contacts as Simulation::contacts() lists them. With
    /// @p forces_known false the contacts say only which particles touch (the
    /// free surface's criterion): the window's force and stress sums leave
    /// the sample out, so that they average the samples with forces.
    const ObservableRow &sample(const ParticleSet &particles,
                                const std::vector<Simulation::ContactRecord> &contacts,
                                std::int64_t step, double time, double rotations,
                                bool forces_known);

    /// observables.csv, trajectories.csv, forces_by_diameter.csv,
    /// stress_profiles.csv and velocity_fields.h5 in @p directory, each atomically.
    void write_files(const std::filesystem::path &directory) const;

    void write_checkpoint(base::Hdf5Writer &file, const std::string &group) const;
    void read_checkpoint(const base::Hdf5Reader &file, const std::string &group);

    const std::vector<ObservableRow> &rows() const { return series; }
    /// The mean of each row field over the rows in the averaging window.
    ObservableRow window_average() const;
    /// The standard deviation and range of beta (from the vertical) and of
    /// n+ over the averaging window.
    struct Spread
    {
      double beta_deviation, beta_min, beta_max;
      double active_deviation, active_min, active_max;
      std::int64_t samples;
    };
    Spread window_spread() const;
    std::vector<ClassForces> class_forces() const;

    double window_start() const { return averaging_from; } ///< [rotations]
    double mixing_cell_size() const { return cell_size; }  ///< [m]
    double zone_d_radius() const { return radius_d; }      ///< [m]

  private:
    struct Surface
    {
      double slope = NAN; ///< dz/dx of the fitted line
      double intercept = NAN;
      double rms_deviation = NAN;
      double largest_deviation = NAN;
    };
    Surface fit_free_surface(const ParticleSet &particles,
                             const std::vector<int> &contacts_per_particle) const;
    void mixing_indices(const ParticleSet &particles, ObservableRow &row) const;
    /// The window's sums of one sample; the forces and the virials only
    /// where @p forces_known.
    void accumulate_window(const ParticleSet &particles, const Surface &surface,
                           const std::vector<Vector> &contact_force,
                           const std::vector<Eigen::Matrix3d> &virial, bool forces_known);

    DrumGeometry geometry;
    SizeClasses classes;
    ObservableParameters parameters;
    double d_max;
    double bin;            ///< bin side [m]
    double cell_size;      ///< mixing cells' side [m]
    double averaging_from; ///< [rotations]
    double radius_d = 0;   ///< zone D [m]
    // The tracked particles: index, class, diameter, and start point (0 to 3).
    std::vector<std::int64_t> tracked;
    std::vector<std::int64_t> tracked_class;
    std::vector<double> tracked_diameter;
    std::vector<std::int64_t> tracked_start;
    std::vector<ObservableRow> series;
    std::vector<double> trajectory; ///< per sample: N_r, then x y z of each tracked particle

    // The window's sums. Grids are row-major, x (or y) fastest.
    int nx, ny, nz, n_profile_y, n_profile_r;
    std::vector<double> velocity_xz; ///< per X-Z bin: count, sum vx, vy, vz
    std::vector<double> velocity_yz; ///< per Y-Z bin of the slab |x| < bin: the same
    std::vector<double> force_sums;  ///< per class and component: count, sum, sum of squares
    std::vector<double> profile_y;   ///< per y bin: sum W_yy, sum V_i / 0.6
    std::vector<double> profile_r;   ///< per r bin: sum W_rr, sum V_i / 0.6
  };
} // namespace dem
