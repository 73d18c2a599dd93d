#pragma once

#include <base/enum_names.h>
#include <base/range.h>

#include <cstdint>
#include <limits>
#include <string>
#include <vector>

namespace dem
{
  /// How the particle diameters are drawn from the seed's eq. 4.
  enum class SizeDistribution
  {
    discrete,  ///< n classes equally spaced in d, counts proportional to d^-3
    continuous ///< each diameter drawn from P(d) ~ d^-3 on [d_min, d_max]
  };
  inline constexpr base::EnumNames<SizeDistribution, 2> size_distribution_names{
      {{SizeDistribution::discrete, "discrete"}, {SizeDistribution::continuous, "continuous"}}};

  /// The particle sample (seed paper, section 2 and eq. 4).
  struct SampleParameters
  {
    static constexpr base::Range n_particles_range{1, 2.0e9};
    static constexpr base::Range size_ratio_range{1, 100};
    static constexpr base::Range minimum_diameter_range{0, 1, true};
    static constexpr base::Range n_size_classes_range{1, 64};
    static constexpr base::Range filling_degree_range{0, 0.6, true};
    static constexpr base::Range random_seed_range{0, 2147483647.0};

    std::int64_t n_particles = 50000;
    double size_ratio = 5.0;         ///< d_max / d_min
    double minimum_diameter = 10e-6; ///< d_min [m]
    std::int64_t n_size_classes = 5;
    SizeDistribution size_distribution = SizeDistribution::discrete;
    double filling_degree = 0.2; ///< bulk volume of the bed / drum volume
    std::int64_t random_seed = 1;
    /// A LAMMPS data file to turn the drum from, instead of filling and
    /// settling it; empty: fill and settle.
    std::string start_state;

    void validate() const;
  };

  /// The drum and its motion. Diameter and length 0 mean "from the filling".
  struct DrumParameters
  {
    static constexpr base::Range diameter_range{0, 10};
    static constexpr base::Range length_range{0, 10};
    static constexpr base::Range length_to_diameter_ratio_range{0, 100, true};
    static constexpr base::Range froude_number_range{0, 1, true, true};
    static constexpr base::Range rotations_range{0, 1e6};
    static constexpr base::Range settling_energy_fraction_range{0, 1e6, true};
    static constexpr base::Range maximum_settling_time_range{0, 1e3};

    double diameter = 0;                   ///< d_c [m]; 0: from N_p and the filling
    double length = 0;                     ///< 2L [m]; 0: from the diameter
    double length_to_diameter_ratio = 0.4; ///< 2L / d_c when the length is derived
    double froude_number = 0.25;           ///< Fr = Omega^2 d_c / g
    double rotations = 20;
    double settling_energy_fraction =
        0.1; ///< settled: kinetic energy per particle below this m g d_min
    double maximum_settling_time = 0.2; ///< [s] simulated; the run goes on unsettled after it

    void validate() const;
  };

  /// How the drum's observables (dynamic slope, zone shares, mixing indices,
  /// forces, stresses) are sampled and averaged.
  struct ObservableParameters
  {
    static constexpr base::Range averaging_start_range{0, 1e6};
    static constexpr base::Range mixing_cell_size_range{0, 1000, true};
    static constexpr base::Range bin_size_range{0, 100, true};
    static constexpr base::Range surface_fit_share_range{0, 1, true};

    double averaging_start = 5;     ///< N_r where the time averages start
    double mixing_cell_size = 2;    ///< side of the mixing cells, in units of d_max
    double bin_size = 1;            ///< field and profile bins, in units of d_max
    double surface_fit_share = 0.6; ///< middle share of the free surface the line is fitted to

    void validate() const;
  };

  /// How the dashpot term of a contact is advanced in time.
  enum class DashpotIntegration
  {
    explicit_update, ///< force from the current relative velocity (limit dt < 2 m*/gamma)
    implicit_update  ///< unconditionally stable update of the damped relative velocity
  };
  inline constexpr base::EnumNames<DashpotIntegration, 2> dashpot_integration_names{
      {{DashpotIntegration::explicit_update, "explicit"},
       {DashpotIntegration::implicit_update, "implicit"}}};

  /// How the drum's cylindrical wall is represented.
  enum class WallModel
  {
    mesh,    ///< triangulated shell, as the seed's tetrahedral drum
    analytic ///< exact cylinder
  };
  inline constexpr base::EnumNames<WallModel, 2> wall_model_names{
      {{WallModel::mesh, "mesh"}, {WallModel::analytic, "analytic"}}};

  /// What bounds the bed along the drum's axis.
  enum class AxialBoundary
  {
    walls,   ///< two flat lateral walls turning with the drum, as the seed's
    periodic ///< none: a slice of the drum's middle, periodic along the axis
  };
  inline constexpr base::EnumNames<AxialBoundary, 2> axial_boundary_names{
      {{AxialBoundary::walls, "walls"}, {AxialBoundary::periodic, "periodic"}}};

  /// How the dashpot coefficients are set.
  enum class DampingModel
  {
    absolute,   ///< gamma_n, gamma_t the same for every pair (the seed's)
    restitution ///< gamma_n per pair from its reduced mass, for one restitution coefficient
  };
  inline constexpr base::EnumNames<DampingModel, 2> damping_model_names{
      {{DampingModel::absolute, "absolute"}, {DampingModel::restitution, "restitution"}}};

  /// The contact law's force model.
  enum class ContactModel
  {
    linear,       ///< the seed's linear spring-dashpot with a tangential spring
    hertz_mindlin ///< Hertz's normal force, Mindlin's no-slip tangential stiffness
  };
  inline constexpr base::EnumNames<ContactModel, 2> contact_model_names{
      {{ContactModel::linear, "linear"}, {ContactModel::hertz_mindlin, "hertz-mindlin"}}};

  /// One entry of DEM/Class pair coefficients: the value of one contact
  /// parameter for the contacts between two size classes, or a class and
  /// the walls.
  struct ClassPairEntry
  {
    static constexpr int wall = -1;
    int first;  ///< size class, 0 the smallest
    int second; ///< size class, or wall
    std::string key;
    double value;
  };

  /// The contact law with Coulomb friction: the seed's linear spring-dashpot
  /// (Table 1), or Hertz-Mindlin.
  struct ContactParameters
  {
    static constexpr base::Range stiffness_range{0, std::numeric_limits<double>::max(), true};
    static constexpr base::Range damping_range{0};
    static constexpr base::Range friction_coefficient_range{0, 10};
    static constexpr base::Range restitution_range{0, 1, true};
    static constexpr base::Range young_modulus_range{0, 1e13, true};
    static constexpr base::Range poisson_ratio_range{-1, 0.5, true};

    ContactModel contact_model = ContactModel::linear;

    double normal_stiffness = 100;     ///< k_n [N/m]
    double tangential_stiffness = 80;  ///< k_t [N/m]
    double normal_damping = 5e-5;      ///< gamma_n [N s/m]
    double tangential_damping = 5e-5;  ///< gamma_t [N s/m]
    double friction_coefficient = 0.5; ///< mu
    DashpotIntegration dashpot_integration = DashpotIntegration::implicit_update;
    DampingModel damping_model = DampingModel::absolute;
    double restitution_coefficient = 0.5; ///< e of every pair (restitution model, Hertz-Mindlin)
    /// E [Pa] of particles and walls (Hertz-Mindlin): a 10 um pair at an overlap
    /// of 1 % of its diameter then has the seed's 100 N/m as its tangent stiffness.
    double young_modulus = 1.8e8;
    double poisson_ratio = 0.3; ///< nu (Hertz-Mindlin)
    /// Values for particular pairs of size classes (DEM/Class pair
    /// coefficients, parse_class_pairs): "0 4: friction coefficient 0.3; 0 wall: ...".
    std::string class_pair_coefficients;

    /// Sets the parameter that the class-pair key @p key names.
    void set(const std::string &key, double value);
    /// Checks every value, the class-pair entries with them, the class
    /// indices below @p n_classes (0: not checked).
    void validate(int n_classes = 0) const;
  };

  /// Parses DEM/Class pair coefficients: entries separated by ';', each
  /// `A B: key value, key value` with A and B size classes (0 the smallest)
  /// or `wall`, the keys those of contact_parameter_keys. Throws InputError
  /// naming the entry and what is wrong.
  std::vector<ClassPairEntry> parse_class_pairs(const std::string &text);

  /// The contact parameters a class-pair entry may set, as it names them.
  std::vector<std::string> contact_parameter_keys();

  /// Everything the DEM engine needs besides the sample and the drum.
  struct SimulationParameters
  {
    static constexpr base::Range time_step_range{0, 1, true};
    static constexpr base::Range density_range{0, 1e5, true};
    static constexpr base::Range neighbor_skin_range{0, 10, true};
    static constexpr base::Range wall_mesh_segments_range{8, 100000};
    static constexpr base::Range maximum_overlap_range{0, 1, true};

    double time_step = 1e-7; ///< dt [s]
    double density = 3500;   ///< particle density [kg/m^3]
    bool allow_unstable_time_step = false;
    /// Runs a time step beyond the packed-cluster spring limits of the
    /// smallest class (warned on the console and in summary.json); beyond the
    /// limits of one pair it is still refused.
    bool allow_beyond_cluster_limits = false;
    double neighbor_skin = 0.3; ///< Verlet skin in units of d_min
    WallModel wall_model = WallModel::mesh;
    AxialBoundary axial_boundary = AxialBoundary::walls;
    std::int64_t wall_mesh_segments = 96; ///< triangles around the generated shell: 2 per segment
    std::string wall_mesh_file;   ///< STL of the whole drum (shell and end caps); empty: generated
    double maximum_overlap = 0.1; ///< blow-up: an overlap above this share of d_min
    ContactParameters contact;

    void validate() const;
  };
} // namespace dem
