#pragma once

#include <base/physical_constants.h>
#include <coupling/coarse_graining.h>

#include <base/enum_names.h>
#include <dem/parameters.h>

#include <base/progress_reporter.h>

#include <nlohmann/json.hpp>

#include <filesystem>

namespace coupling
{
  inline constexpr base::EnumNames<KernelType, 2> kernel_names{
      {{KernelType::lucy, "lucy"}, {KernelType::gaussian, "gaussian"}}};

  enum class WidthUnit
  {
    mean_diameter, ///< w in units of the volume-weighted mean diameter
    metre
  };
  inline constexpr base::EnumNames<WidthUnit, 2> width_unit_names{
      {{WidthUnit::mean_diameter, "mean diameter"}, {WidthUnit::metre, "m"}}};

  /// The `Coarse graining` section of a case.
  struct CoarseGrainingParameters
  {
    static constexpr base::Range width_range{0, 1e3, true};
    static constexpr base::Range grid_spacing_range{0, 1, true};
    static constexpr base::Range slab_half_length_range{0, 1e3};
    static constexpr base::Range reference_solid_fraction_range{0, 1, true};
    static constexpr base::Range mesh_refinements_range{0, 8};
    static constexpr base::Range element_degree_range{1, 4};

    KernelType kernel = KernelType::lucy;
    double width = 1; ///< w, in units of WidthUnit
    WidthUnit width_unit = WidthUnit::mean_diameter;
    double grid_spacing = 0.25;  ///< node spacing in units of w
    double slab_half_length = 0; ///< [m]; 0: the whole drum length
    bool volume_grid = false;    ///< also the 3-D fields
    bool contact_stress = true;  ///< the line integrals along the branches
    double reference_solid_fraction = base::bulk_solid_fraction;
    std::int64_t mesh_refinements = 4; ///< of the bed mesh's 4 coarse cells
    std::int64_t element_degree = 2;   ///< of the Lagrange elements the fields are projected on

    void validate() const;
  };

  /// The coarse-graining stage of run_case: every snapshot of the DEM run in
  /// @p dem_directory (snapshots/rotation_N.h5 and the final particles.h5)
  /// on the drum's cross-section, along y and along the r axis normal to the
  /// free surface (and in 3-D if asked), with the time average over the
  /// averaging window, written under @p output / "fields"; the averaged
  /// cross-section is then projected onto a mesh of the bed
  /// (fields/bed_average.vtu). @p dem_summary is
  /// the "dem" section of that run's summary.json, @p dem_parameters its
  /// "parameters". Returns the "coarse_graining" section of summary.json.
  /// Reports its progress in snapshots on stderr in the style @p progress.
  nlohmann::json run_coarse_graining_stage(
      const CoarseGrainingParameters &parameters, double averaging_start,
      const nlohmann::json &dem_summary, const nlohmann::json &dem_parameters,
      const std::filesystem::path &dem_directory, const std::filesystem::path &output,
      base::ProgressReporter::Style progress = base::ProgressReporter::Style::quiet);
} // namespace coupling
