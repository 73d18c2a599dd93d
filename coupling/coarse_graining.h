#pragma once

#include <base/physical_constants.h>
#include <coupling/coarse_graining_kernel.h>

#include <dem/simulation.h>

#include <Eigen/Core>

#include <array>
#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

namespace coupling
{
  /// One stored DEM state: the particles and the contacts of one step, as
  /// in <output>/snapshots/rotation_N.h5 and <output>/particles.h5.
  struct ParticleSnapshot
  {
    struct Contact
    {
      std::int64_t i;        ///< the particle the force acts on
      std::int64_t j;        ///< the other particle, -1 for a wall
      Eigen::Vector3d point; ///< the contact point [m]
      Eigen::Vector3d force; ///< on i from j [N]
      /// From j's centre (its periodic image that touches i) or the wall's
      /// contact point to i's centre; where absent (older snapshots, LAMMPS
      /// dumps), from the positions.
      std::optional<Eigen::Vector3d> branch;
    };

    std::vector<Eigen::Vector3d> position; ///< [m]
    std::vector<Eigen::Vector3d> velocity; ///< [m/s]
    std::vector<double> radius;            ///< [m]
    std::vector<double> mass;              ///< [kg]
    std::vector<int> size_class;
    int n_classes = 0;
    std::vector<Contact> contacts;
    double time = 0;      ///< [s]
    double rotations = 0; ///< N_r since the drum started turning

    double volume(std::size_t i) const;
    /// The volume-weighted mean diameter sum V_i d_i / sum V_i: the d-bar
    /// of the continuum model (sum of c_k d_k), 30 um for the seed's PSD at
    /// alpha = 5, where the number mean is 12 um.
    double mean_diameter() const;
  };

  /// Reads a snapshot written by the DEM stage; the masses follow from
  /// @p density [kg/m^3], the number of classes is @p n_classes.
  ParticleSnapshot read_particle_snapshot(const std::filesystem::path &file, double density,
                                          int n_classes);

  /// The state of @p simulation's last step, which must have recorded its
  /// contact forces (dem::Simulation::record_contact_forces).
  ParticleSnapshot snapshot_of(const dem::Simulation &simulation, int n_classes,
                               double rotations = 0);

  /// The coordinates a field is resolved in, all in the lab frame.
  enum class Coordinates
  {
    volume,        ///< (x, y, z)
    cross_section, ///< (x, z), averaged over y within the slab
    along_y,       ///< y, a mean over the bed's slice at each y
    along_line     ///< s = (x - origin) . n in the x-z plane, a mean over the slice at each s
  };

  /// A regular grid of nodes origin + spacing * (i_0, ..., i_{dim-1}).
  struct Grid
  {
    Coordinates coordinates = Coordinates::cross_section;
    std::vector<double> origin; ///< one per grid dimension [m]
    double spacing = 0;         ///< [m]
    std::vector<std::size_t> n; ///< nodes per grid dimension

    int dimension() const { return static_cast<int>(n.size()); }
    std::size_t n_nodes() const;
  };

  /// How the particles are spread onto the grid.
  struct CoarseGrainingSettings
  {
    KernelType kernel = KernelType::lucy;
    double width = 0; ///< w [m]
    /// cross_section: the particles (by centre) and contacts (by contact
    /// point) with |y - slab_centre| < slab_half_length are averaged over
    /// the slab's length 2 slab_half_length.
    double slab_centre = 0;
    double slab_half_length = 0;
    /// along_line: the line's origin (x, z) and unit direction (n_x, n_z).
    std::array<double, 2> line_origin{{0, 0}};
    std::array<double, 2> line_direction{{0, 1}};
    /// The 1-D profiles are means over the bed's slice at each coordinate,
    /// whose bulk volume is taken as its solid volume over this fraction (as
    /// the stress profiles of the DEM's observables).
    double reference_solid_fraction = base::bulk_solid_fraction;
  };

  /// The fields of docs/coarse_graining.md on a grid, node by node: vectors
  /// have 3 components and tensors 9 (row-major, a_xx a_xy a_xz a_yx ...),
  /// whatever the grid's dimension. Stress is positive in compression.
  struct CoarseGrainedFields
  {
    Grid grid;
    int n_classes = 0;
    /// volume: nu; cross_section: nu averaged over the slab; 1-D: the solid
    /// volume per unit length of the coordinate [m^3/m], the profiles' weight.
    std::vector<double> volume_fraction;
    std::vector<double> class_volume_fraction; ///< per node, n_classes values, as above
    /// nu_k u_k = sum_{i in k} V_i v_i phi: per node, n_classes vectors of 3
    /// (class k's velocity u_k is this over nu_k) [m/s, times nu's unit]
    std::vector<double> class_volume_flux;
    std::vector<double> density;        ///< rho [kg/m^3]
    std::vector<double> momentum;       ///< rho u [kg/(m^2 s)]
    std::vector<double> velocity;       ///< u = rho u / rho [m/s]
    std::vector<double> kinetic_stress; ///< sum m v' (x) v' phi, v' = v - u [Pa]
    std::vector<double> contact_stress; ///< sum l (x) f psi [Pa]
    /// L_ab = du_a/dx_b from a kernel-weighted least-squares fit of an
    /// affine velocity to the particles (exact for affine motion); zero along
    /// the directions the grid averages over. [1/s]
    std::vector<double> velocity_gradient;
    std::vector<double> shear_rate;           ///< sqrt(2 E:E), E = (L + L^T)/2 [1/s]
    std::vector<double> pressure;             ///< tr(sigma)/3, sigma = kinetic + contact [Pa]
    std::vector<double> granular_temperature; ///< tr(kinetic stress)/(3 rho) [m^2/s^2]

    /// c_k = nu_k / nu at @p node, 0 where there are no particles.
    double concentration(std::size_t node, int k) const;
    /// Component @p a of class k's velocity u_k at @p node, 0 where it has
    /// no particles.
    double class_velocity(std::size_t node, int k, int a) const;
    /// Component @p a of the volume-averaged velocity sum_k nu_k u_k / nu,
    /// against which the classes segregate.
    double volume_averaged_velocity(std::size_t node, int a) const;
  };

  /// The particle fields (everything but the contact stress) and the
  /// contact stress of @p snapshot on @p grid. Cost: each particle visits
  /// the nodes within the kernel's cutoff, each contact those within the
  /// cutoff of its branch; OpenMP threads take rows of nodes, so the result
  /// does not depend on the number of threads.
  CoarseGrainedFields coarse_grain(const ParticleSnapshot &snapshot, const Grid &grid,
                                   const CoarseGrainingSettings &settings,
                                   bool with_contact_stress = true);

  /// The contact stress alone, into @p fields (for timing it separately).
  void add_contact_stress(const ParticleSnapshot &snapshot, const CoarseGrainingSettings &settings,
                          CoarseGrainedFields &fields);

  /// The time average of fields on one grid, snapshot by snapshot: the
  /// extensive fields average linearly, and the ratios (velocity, velocity
  /// gradient, temperature) follow from the averaged sums, so that the mean
  /// kinetic stress holds the fluctuations of u between snapshots too.
  class TimeAverage
  {
  public:
    void add(const CoarseGrainedFields &fields);
    std::size_t size() const { return count; }
    CoarseGrainedFields result() const;

  private:
    std::size_t count = 0;
    CoarseGrainedFields sum;               ///< extensive fields summed
    std::vector<double> momentum_flux;     ///< sum m v (x) v phi, summed
    std::vector<double> weighted_gradient; ///< rho L, summed
  };
} // namespace coupling
