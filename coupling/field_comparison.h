#pragma once

#include <coupling/bed_mesh.h>
#include <coupling/coarse_graining.h>

#include <continuum/segregation_problem.h>

#include <nlohmann/json.hpp>

#include <filesystem>
#include <memory>
#include <vector>

namespace coupling
{
  /// c_k = nu_k / nu of a cross-section's fields at each node where the
  /// bed is (nu above a tenth of its 95th percentile), elsewhere the mean
  /// composition of those nodes: a mixture everywhere, sum c_k = 1. Per
  /// node, classes fastest.
  std::vector<double> concentrations_of(const CoarseGrainedFields &fields);

  /// The continuum's concentrations against the coarse-grained DEM's, class
  /// by class, at the times of the DEM's snapshots: the L2 norm of
  /// c_k - c_k^DEM over the bed divided by sqrt(area) (an rms), and its
  /// largest value at the quadrature points; and the continuum's c_k at the
  /// nodes of the DEM's grid, for maps beside the DEM's.
  class FieldComparison
  {
  public:
    /// The snapshots of @p cross_section (fields/cross_section.h5) from its
    /// first, where the continuum starts, to @p rotations later.
    FieldComparison(const std::filesystem::path &cross_section, double rotations,
                    const BedRegion &bed, std::vector<double> diameters);

    /// N_r of the next snapshot after the continuum's start, or infinity.
    double next_rotations() const;
    /// Compares @p problem, which has reached next_rotations() or passed it
    /// by @p time_offset rotations (less than a step), with that snapshot.
    void record(const continuum::SegregationProblem<2> &problem, double time_offset);

    /// Writes @p folder/field_differences.csv and (one process only)
    /// @p folder/fields_on_grid.h5 (with the classes' diameters_m); returns
    /// the summary's section.
    nlohmann::json write(const std::filesystem::path &folder) const;

  private:
    struct Row
    {
      double rotations;   ///< of the DEM's run
      double time_offset; ///< of the continuum's state past the snapshot [rotations]
      std::vector<double> rms, largest;
    };

    std::vector<CoarseGrainedFields> snapshots;
    std::vector<double> snapshot_rotations; ///< since the continuum's start
    double start_rotations = 0;             ///< the first snapshot's N_r in the DEM's run
    std::vector<std::unique_ptr<GridFunction<2>>> targets;
    BedRegion bed;
    std::vector<double> diameters; ///< d_k [m], for the maps' mean diameter
    std::vector<Row> rows;
    std::vector<std::vector<double>> maps; ///< per row: c_k at the grid's nodes, NaN off the bed
  };
} // namespace coupling
