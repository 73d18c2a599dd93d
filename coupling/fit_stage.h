#pragma once

#include <continuum/segregation_problem.h>

#include <nlohmann/json.hpp>

#include <filesystem>
#include <vector>

namespace coupling
{
  /// What the fit takes from the DEM side.
  struct FitInputs
  {
    std::filesystem::path cross_section; ///< fields/cross_section.h5
    double drum_radius = 0;              ///< [m]
    std::vector<double> diameters;       ///< d_k [m]
    continuum::SegregationClosure closure = continuum::SegregationClosure::polydisperse;
    /// The DEM run's folder: its snapshots/ and snapshots/lagged/ give the
    /// displacements behind the fit of A.
    std::filesystem::path dem_directory;
    double density = 0; ///< of the particles [kg/m^3]
    /// Continuum/Diffusion coefficient: the A whose diffusive velocity the
    /// fit of S takes out where the displacements give none.
    double case_diffusion_coefficient = 0;
  };

  /// The fit stage of run_case: the kinematic estimate of A from the
  /// particles' displacements along the bed's surface normal over the lags
  /// after each snapshot, then of S from the segregation velocities of the
  /// coarse-grained cross-section (its average, and each snapshot for the
  /// 95 % interval) in the flowing layer along that normal, with the
  /// diffusive velocity of that A (or of the case's) taken out. Writes
  /// fit/segregation_velocity.csv and fit/displacements.csv (the data behind
  /// them) and fit/kinematic_fit.json under @p output and returns the "fit"
  /// section of summary.json.
  nlohmann::json run_fit_stage(const FitInputs &inputs, const std::filesystem::path &output);
} // namespace coupling
