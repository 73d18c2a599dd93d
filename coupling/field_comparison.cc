#include <coupling/coarse_graining_io.h>
#include <coupling/field_comparison.h>

#include <base/atomic_file.h>
#include <base/hdf5_file.h>

#include <deal.II/base/mpi.h>
#include <deal.II/base/quadrature.h>
#include <deal.II/fe/fe_values.h>
#include <deal.II/grid/grid_tools.h>
#include <deal.II/lac/vector.h>

#include <algorithm>
#include <cmath>
#include <iomanip>
#include <limits>
#include <utility>

namespace coupling
{
  namespace fs = std::filesystem;

  std::vector<double> concentrations_of(const CoarseGrainedFields &fields)
  {
    const std::size_t n_nodes = fields.volume_fraction.size();
    const int n = fields.n_classes;
    std::vector<double> sorted = fields.volume_fraction;
    std::sort(sorted.begin(), sorted.end());
    const double threshold = 0.1 * sorted[std::size_t(0.95 * (n_nodes - 1))];
    std::vector<double> c(n_nodes * n, 0.0), mean(n, 0.0);
    double total = 0;
    for (std::size_t node = 0; node < n_nodes; ++node)
      if (fields.volume_fraction[node] > threshold)
        for (int k = 0; k < n; ++k)
          {
            c[node * n + k] = fields.concentration(node, k);
            mean[k] += fields.class_volume_fraction[node * n + k];
            total += fields.class_volume_fraction[node * n + k];
          }
    for (std::size_t node = 0; node < n_nodes; ++node)
      if (!(fields.volume_fraction[node] > threshold))
        for (int k = 0; k < n; ++k)
          c[node * n + k] = mean[k] / total;
    return c;
  }

  namespace
  {
    /// The continuum's c_k at the nodes of @p grid inside @p bed (node by
    /// node, classes fastest), NaN elsewhere and where no cell holds the
    /// node (between the mapped wall and the drum's circle).
    std::vector<double> values_at_nodes(const continuum::SegregationProblem<2> &problem,
                                        const Grid &grid, const BedRegion &bed)
    {
      const auto &dofs = problem.dofs();
      const auto &fe = dofs.get_fe();
      const unsigned int n = fe.n_components();
      const dealii::Vector<double> c(problem.concentrations());
      std::vector<double> values(grid.n_nodes() * n, std::numeric_limits<double>::quiet_NaN());
      dealii::GridTools::Cache<2> cache(dofs.get_triangulation(), problem.mapping_of_the_bed());
      dealii::Vector<double> at(n);
      for (std::size_t i = 0; i < grid.n[0]; ++i)
        for (std::size_t k = 0; k < grid.n[1]; ++k)
          {
            const dealii::Point<2> p(grid.origin[0] + i * grid.spacing,
                                     grid.origin[1] + k * grid.spacing);
            if (p.norm() >= bed.radius || p * bed.normal >= bed.offset)
              continue;
            const auto [cell, unit] = dealii::GridTools::find_active_cell_around_point(cache, p);
            if (cell.state() != dealii::IteratorState::valid)
              continue;
            dealii::FEValues<2> values_here(problem.mapping_of_the_bed(), fe,
                                            dealii::Quadrature<2>(unit), dealii::update_values);
            values_here.reinit(typename dealii::DoFHandler<2>::active_cell_iterator(
                &dofs.get_triangulation(), cell->level(), cell->index(), &dofs));
            std::vector<dealii::Vector<double>> one(1, dealii::Vector<double>(n));
            values_here.get_function_values(c, one);
            for (unsigned int j = 0; j < n; ++j)
              values[(i * grid.n[1] + k) * n + j] = one[0](j);
          }
      return values;
    }
  } // namespace

  FieldComparison::FieldComparison(const fs::path &cross_section, double rotations,
                                   const BedRegion &bed, std::vector<double> diameters)
      : bed(bed)
      , diameters(std::move(diameters))
  {
    std::vector<double> all_rotations;
    std::vector<CoarseGrainedFields> all = read_snapshot_fields(cross_section, &all_rotations);
    start_rotations = all_rotations.front();
    for (std::size_t s = 1; s < all.size(); ++s)
      if (all_rotations[s] - start_rotations <= rotations + 1e-9)
        {
          snapshot_rotations.push_back(all_rotations[s] - start_rotations);
          targets.push_back(std::make_unique<GridFunction<2>>(
              all[s].grid, concentrations_of(all[s]), all[s].n_classes));
          snapshots.push_back(std::move(all[s]));
        }
  }

  double FieldComparison::next_rotations() const
  {
    return rows.size() < snapshot_rotations.size() ? snapshot_rotations[rows.size()] : INFINITY;
  }

  void FieldComparison::record(const continuum::SegregationProblem<2> &problem, double time_offset)
  {
    const std::size_t s = rows.size();
    const unsigned int n = snapshots[s].n_classes;
    Row row{start_rotations + snapshot_rotations[s], time_offset, {}, {}};
    for (unsigned int k = 0; k < n; ++k)
      {
        row.rms.push_back(problem.l2_error(k, *targets[s]) / std::sqrt(bed.area()));
        row.largest.push_back(problem.max_error(k, *targets[s]));
      }
    rows.push_back(std::move(row));
    if (dealii::Utilities::MPI::n_mpi_processes(MPI_COMM_WORLD) == 1)
      maps.push_back(values_at_nodes(problem, snapshots[s].grid, bed));
  }

  nlohmann::json FieldComparison::write(const fs::path &folder) const
  {
    if (rows.empty())
      return {{"skipped", "no DEM snapshot within the continuum's rotations"}};
    const bool writes = dealii::Utilities::MPI::this_mpi_process(MPI_COMM_WORLD) == 0;
    const unsigned int n = snapshots.front().n_classes;
    if (writes)
      base::write_text_file_atomically(folder / "field_differences.csv", [&](std::ostream &out) {
        out << "rotations,size_class,rms_difference,max_difference\n" << std::setprecision(10);
        for (const Row &row : rows)
          for (unsigned int k = 0; k < n; ++k)
            out << row.rotations << ',' << k << ',' << row.rms[k] << ',' << row.largest[k] << '\n';
      });
    nlohmann::json section = {{"files", {{"field_differences", "continuum/field_differences.csv"}}},
                              {"snapshots", rows.size()}};
    // The last snapshot's and the worst over the run, each the largest over the classes.
    auto largest = [](const std::vector<double> &values) {
      return *std::max_element(values.begin(), values.end());
    };
    double worst_rms = 0, worst_max = 0;
    for (const Row &row : rows)
      {
        worst_rms = std::max(worst_rms, largest(row.rms));
        worst_max = std::max(worst_max, largest(row.largest));
      }
    section["last"] = {{"rotations", rows.back().rotations},
                       {"rms_difference", rows.back().rms},
                       {"max_difference", rows.back().largest}};
    section["largest_rms_difference"] = worst_rms;
    section["largest_max_difference"] = worst_max;
    std::vector<double> offsets;
    for (const Row &row : rows)
      offsets.push_back(row.time_offset);
    section["time_offsets_rotations"] = offsets;
    section["definition"] = "per class: ||c_k - c_k(DEM)||_L2(bed) / sqrt(area), and the largest "
                            "|c_k - c_k(DEM)| at the quadrature points";
    if (writes && maps.size() == rows.size())
      {
        // As fields/cross_section.h5 stores a cross-section: (z, 1, x), x fastest.
        const Grid &grid = snapshots.front().grid;
        base::Hdf5Writer file(folder / "fields_on_grid.h5");
        for (std::size_t s = 0; s < rows.size(); ++s)
          {
            const std::string group = "snapshot_" + std::to_string(s + 1);
            for (unsigned int k = 0; k < n; ++k)
              {
                std::vector<double> stored(grid.n_nodes());
                for (std::size_t i = 0; i < grid.n[0]; ++i)
                  for (std::size_t z = 0; z < grid.n[1]; ++z)
                    stored[z * grid.n[0] + i] = maps[s][(i * grid.n[1] + z) * n + k];
                file.write(group + "/concentration_class_" + std::to_string(k), stored,
                           {grid.n[1], 1, grid.n[0]});
              }
            file.write_attribute(group, "rotations", rows[s].rotations);
          }
        file.write("diameters_m", diameters);
        file.commit();
        section["files"]["fields_on_grid"] = "continuum/fields_on_grid.h5";
      }
    return section;
  }
} // namespace coupling
