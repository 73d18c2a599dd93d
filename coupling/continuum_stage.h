#pragma once

#include <base/physical_constants.h>
#include <continuum/segregation_problem.h>

#include <base/enum_names.h>
#include <base/progress_reporter.h>
#include <dem/parameters.h>

#include <nlohmann/json.hpp>

#include <filesystem>
#include <limits>
#include <string>
#include <vector>

namespace coupling
{
  /// Where the continuum's flow comes from.
  enum class KinematicsSource
  {
    dem_fields,   ///< the coarse-grained DEM velocity (Leray-projected) and shear rate
    flowing_layer ///< the analytic flowing layer (continuum::FlowingLayer)
  };
  inline constexpr base::EnumNames<KinematicsSource, 2> kinematics_source_names{
      {{KinematicsSource::dem_fields, "dem fields"},
       {KinematicsSource::flowing_layer, "flowing layer"}}};

  /// The direction e of segregation.
  enum class SegregationDirection
  {
    surface_normal,   ///< the free surface's normal
    pressure_gradient ///< -grad p / |grad p| of the coarse-grained DEM pressure
  };
  inline constexpr base::EnumNames<SegregationDirection, 2> segregation_direction_names{
      {{SegregationDirection::surface_normal, "surface normal"},
       {SegregationDirection::pressure_gradient, "pressure gradient"}}};

  enum class InitialMixture
  {
    first_snapshot, ///< c_k of the DEM's first snapshot after settling
    uniform         ///< the sample's mean composition everywhere
  };
  /// Where S and A come from.
  enum class CoefficientSource
  {
    inverse_fit,   ///< the inverse fit's S and A, which the fit stage then runs
    kinematic_fit, ///< the kinematic fit's S, the case's A
    case_values    ///< Continuum/Segregation coefficient and Diffusion coefficient
  };
  inline constexpr base::EnumNames<CoefficientSource, 3> coefficient_source_names{
      {{CoefficientSource::inverse_fit, "inverse fit"},
       {CoefficientSource::kinematic_fit, "kinematic fit"},
       {CoefficientSource::case_values, "case"}}};

  /// What the inverse fit matches.
  enum class InverseFitTarget
  {
    fields, ///< the coarse-grained concentrations c_k over the bed
    shares  ///< zone D's share and the radial segregation index
  };
  inline constexpr base::EnumNames<InverseFitTarget, 2> inverse_fit_target_names{
      {{InverseFitTarget::fields, "fields"}, {InverseFitTarget::shares, "shares"}}};

  inline constexpr base::EnumNames<InitialMixture, 2> initial_mixture_names{
      {{InitialMixture::first_snapshot, "first snapshot"}, {InitialMixture::uniform, "uniform"}}};

  /// The `Continuum` section of a case (docs/continuum.md).
  struct ContinuumParameters
  {
    static constexpr base::Range layer_thickness_range{0, 1, true};
    static constexpr base::Range slope_angle_range{0, 90, true, true};
    static constexpr base::Range pressure_gradient_scale_range{0, 1e3};
    static constexpr base::Range segregation_coefficient_range{0, 1e3};
    static constexpr base::Range diffusion_coefficient_range{0, 1e3};
    static constexpr base::Range minimum_diffusivity_range{0, 1e3, true};
    static constexpr base::Range dimension_range{2, 3};
    static constexpr base::Range mesh_refinements_range{0, 8};
    static constexpr base::Range layer_refinements_range{0, 4};
    static constexpr base::Range axial_layers_range{0, 4096};
    static constexpr base::Range element_degree_range{1, 4};
    static constexpr base::Range time_step_range{0, 1, true};
    static constexpr base::Range rotations_range{0, 1e4};
    static constexpr base::Range output_interval_range{0, 1e4, true};
    static constexpr base::Range tolerance_range{0, 1, true, true};
    static constexpr base::Range inverse_fit_maximum_runs_range{1, 10000};

    KinematicsSource kinematics = KinematicsSource::dem_fields;
    double layer_thickness = 0.15; ///< delta_0 / L_f of the flowing layer
    double slope_angle = 40; ///< of the free surface from the horizontal without DEM fields [deg]
    SegregationDirection direction = SegregationDirection::surface_normal;
    double pressure_gradient_scale = 0.1; ///< g_0 in units of rho_bulk |g|
    continuum::SegregationClosure closure = continuum::SegregationClosure::polydisperse;
    std::vector<double> class_profile; ///< p_k of the per-class closure with case coefficients
    CoefficientSource coefficients = CoefficientSource::inverse_fit;
    InverseFitTarget inverse_fit_target = InverseFitTarget::fields;
    std::int64_t inverse_fit_maximum_runs = 40; ///< continuum runs before the fit stops
    double segregation_coefficient = 0.26;      ///< C in S = C d_min
    double diffusion_coefficient = 0.042;       ///< A
    double minimum_diffusivity = 0.01;          ///< D_min in units of A Omega dbar^2
    std::int64_t dimension = 2;
    std::int64_t mesh_refinements = 4;
    std::int64_t layer_refinements = 0; ///< more, in the flowing layer
    std::int64_t axial_layers = 0;      ///< of cells along the drum in 3-D; 0: as long as wide
    std::int64_t element_degree = 1;
    continuum::Stabilisation stabilisation = continuum::Stabilisation::supg;
    bool discontinuity_capturing = true;

    continuum::TimeScheme time_scheme = continuum::TimeScheme::bdf2;
    double time_step = 0.02;           ///< [drum periods]
    double nonlinear_tolerance = 1e-6; ///< largest nodal change of the last Newton iteration
    double newton_forcing_term = 1e-6; ///< GMRES's residual reduction in a Newton iteration
    double rotations = 0;              ///< to simulate; 0: Drum/Rotations
    double output_interval = 1;        ///< between VTU outputs [drum periods]
    InitialMixture initial_mixture = InitialMixture::first_snapshot;

    void validate() const;
  };

  /// What the continuum stage takes from the DEM side: the drum, the
  /// classes and, unless the kinematics are analytic and the mixture
  /// uniform, the coarse-grained cross-section.
  struct ContinuumInputs
  {
    double drum_radius = 0;                  ///< [m]
    double half_length = 0;                  ///< L [m]
    double angular_velocity = 0;             ///< Omega about +y [rad/s]
    double filling_degree = 0;               ///< for the bed without DEM fields
    double bulk_density = 0;                 ///< rho_bulk = 0.6 rho_particle [kg/m^3]
    double gravity = base::standard_gravity; ///< |g| [m/s^2]
    std::vector<double> diameters;           ///< d_k [m]
    std::vector<double> volume_shares;       ///< the sample's volume fraction per class
    double rotations = 0;                    ///< the DEM's, used when Continuum/Rotations = 0
    /// The DEM's output interval [s], on whose multiples its snapshots lie:
    /// the continuum's time step is shortened to divide it, so that its
    /// steps land on the snapshots it is compared with. 0: not known.
    double snapshot_time_grid = 0;
    std::filesystem::path cross_section; ///< fields/cross_section.h5; empty: none
    std::filesystem::path volume;        ///< fields/volume.h5; empty: none
    /// S [m] and A from the fit stage; NaN: none ran (A: only the inverse
    /// fit gives it), and which fit gave them.
    double fitted_segregation_length = std::numeric_limits<double>::quiet_NaN();
    double fitted_diffusion_coefficient = std::numeric_limits<double>::quiet_NaN();
    /// The per-class closure's profile from the kinematic fit [m]; empty: none.
    std::vector<double> fitted_class_profile;
    std::string fitted_by;
  };

  /// The continuum stage of run_case: the advection-segregation-diffusion
  /// model on the bed, from the chosen kinematics and initial mixture, for
  /// the given number of rotations; writes continuum/concentrations.pvd (and
  /// its VTU files) and continuum/zone_shares.csv under @p output, and
  /// returns the "continuum" section of summary.json. Throws base::InputError
  /// when the kinematics or the mixture need fields that @p inputs lacks.
  /// Reports its progress in output intervals on stderr, as @p label, in the
  /// style @p progress (the first MPI process only).
  nlohmann::json
  run_continuum_stage(const ContinuumParameters &parameters, const ContinuumInputs &inputs,
                      const std::filesystem::path &output,
                      base::ProgressReporter::Style progress = base::ProgressReporter::Style::quiet,
                      const std::string &label = "Continuum");

  /// The inverse fit (docs/fit.md): S and A that minimise the rms difference
  /// between the 2-D continuum's concentrations, started from the first
  /// snapshot's, and the coarse-grained snapshots' over the run, from
  /// @p segregation_length and @p diffusion_coefficient. Returns the
  /// "inverse" section of summary.json's "fit".
  /// Reports its progress in continuum runs on stderr in the style @p progress.
  nlohmann::json
  run_inverse_fit(const ContinuumParameters &parameters, const ContinuumInputs &inputs,
                  double segregation_length, double diffusion_coefficient,
                  base::ProgressReporter::Style progress = base::ProgressReporter::Style::quiet);
} // namespace coupling
