#pragma once

#include <coupling/coarse_graining.h>

#include <base/hdf5_file.h>

#include <filesystem>
#include <string>
#include <utility>
#include <vector>

namespace coupling
{
  /// Writes the grid of @p fields (grid/origin_m, grid/nodes, and the
  /// attributes grid_coordinates, spacing_m, n_classes on "/").
  void write_grid(base::Hdf5Writer &file, const CoarseGrainedFields &fields);

  /// Writes @p fields as the datasets of @p group (docs/coarse_graining.md,
  /// "Files"), nodes z slowest and x fastest, with @p rotations and @p time
  /// as the group's attributes.
  void write_coarse_grained_fields(base::Hdf5Writer &file, const std::string &group,
                                   const CoarseGrainedFields &fields, double rotations,
                                   double time);

  /// Reads the fields of @p group of a file that write_grid and
  /// write_coarse_grained_fields wrote (the fitting stage's input).
  CoarseGrainedFields read_coarse_grained_fields(const std::filesystem::path &file,
                                                 const std::string &group);

  /// Every snapshot_K group of @p file, in order, and (if asked) the N_r of
  /// each.
  std::vector<CoarseGrainedFields> read_snapshot_fields(const std::filesystem::path &file,
                                                        std::vector<double> *rotations = nullptr);

  /// An XDMF file beside @p h5 that shows @p groups (each at its rotation)
  /// to ParaView as a time series on the co-rectilinear grid.
  void write_xdmf(const std::filesystem::path &path, const std::filesystem::path &h5,
                  const Grid &grid, int n_classes,
                  const std::vector<std::pair<std::string, double>> &groups);
} // namespace coupling
