#include <coupling/diffusion_fit.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <optional>
#include <stdexcept>
#include <string>

namespace coupling
{
  namespace
  {
    /// The cross-section grid's node nearest to (x, z), or none outside.
    std::optional<std::size_t> nearest_node(const Grid &grid, double x, double z)
    {
      const long i = std::lround((x - grid.origin[0]) / grid.spacing);
      const long k = std::lround((z - grid.origin[1]) / grid.spacing);
      if (i < 0 || k < 0 || i >= static_cast<long>(grid.n[0]) || k >= static_cast<long>(grid.n[1]))
        return std::nullopt;
      return static_cast<std::size_t>(i) * grid.n[1] + static_cast<std::size_t>(k);
    }

    /// The mixture's velocity along e at (x, z), bilinear between the nodes
    /// of the cross-section (clamped to its edge).
    double flow_along(const CoarseGrainedFields &fields, const std::array<double, 2> &e, double x,
                      double z)
    {
      const Grid &grid = fields.grid;
      auto cell = [&](double coordinate, int axis, double &fraction) {
        const double s = std::clamp((coordinate - grid.origin[axis]) / grid.spacing, 0.0,
                                    double(grid.n[axis] - 1));
        const std::size_t lower =
            std::min(static_cast<std::size_t>(s), grid.n[axis] >= 2 ? grid.n[axis] - 2 : 0);
        fraction = s - double(lower);
        return lower;
      };
      double fx = 0, fz = 0;
      const std::size_t i = cell(x, 0, fx), k = cell(z, 1, fz);
      auto at = [&](std::size_t a, std::size_t b) {
        const std::size_t node =
            std::min(a, grid.n[0] - 1) * grid.n[1] + std::min(b, grid.n[1] - 1);
        return e[0] * fields.volume_averaged_velocity(node, 0) +
               e[1] * fields.volume_averaged_velocity(node, 2);
      };
      return (1 - fx) * ((1 - fz) * at(i, k) + fz * at(i, k + 1)) +
             fx * ((1 - fz) * at(i + 1, k) + fz * at(i + 1, k + 1));
    }

    /// Running sums of one size class's displacements in one bin at one lag.
    struct Moments
    {
      double sum = 0, sum_of_squares = 0;
      std::size_t count = 0;
    };

    /// One particle's displacement normal to the flow at each lag, and
    /// where it sits in the bins.
    struct Displacement
    {
      double mixing_term;
      int size_class;
      std::vector<double> normal;
    };

    std::vector<Displacement> displacements_of(const DisplacementRecord &record,
                                               const std::vector<bool> &in_layer,
                                               const std::vector<double> &diameters,
                                               const std::array<double, 2> &e)
    {
      const CoarseGrainedFields &fields = record.fields;
      std::vector<Displacement> found;
      for (std::size_t i = 0; i < record.start.size(); ++i)
        {
          const Eigen::Vector3d &x0 = record.start[i];
          const auto node = nearest_node(fields.grid, x0.x(), x0.z());
          if (!node || !in_layer[*node])
            continue;
          double mean_diameter = 0;
          for (int k = 0; k < fields.n_classes; ++k)
            mean_diameter += fields.concentration(*node, k) * diameters[k];
          Displacement d{
              fields.shear_rate[*node] * mean_diameter * mean_diameter, record.size_class[i], {}};
          const double u0 = flow_along(fields, e, x0.x(), x0.z());
          for (std::size_t j = 0; j < record.lags.size(); ++j)
            {
              const Eigen::Vector3d &x = record.later[j][i];
              const double u = flow_along(fields, e, x.x(), x.z());
              d.normal.push_back(e[0] * (x.x() - x0.x()) + e[1] * (x.z() - x0.z()) -
                                 0.5 * (u0 + u) * record.lags[j]);
            }
          found.push_back(std::move(d));
        }
      return found;
    }

    /// Half the slope of the variance against the lag: least squares with an
    /// intercept, through the origin with one lag.
    double diffusion_of(const std::vector<double> &lags, const std::vector<double> &variance)
    {
      const std::size_t n = lags.size();
      if (n == 1)
        return variance[0] / (2 * lags[0]);
      double mean_t = 0, mean_v = 0;
      for (std::size_t j = 0; j < n; ++j)
        {
          mean_t += lags[j] / n;
          mean_v += variance[j] / n;
        }
      double tv = 0, tt = 0;
      for (std::size_t j = 0; j < n; ++j)
        {
          tv += (lags[j] - mean_t) * (variance[j] - mean_v);
          tt += (lags[j] - mean_t) * (lags[j] - mean_t);
        }
      return 0.5 * tv / tt;
    }

    /// The bins of @p displacements between @p edges of gammadot dbar^2.
    std::vector<DiffusionBin> bins_of(const std::vector<Displacement> &displacements,
                                      const std::vector<double> &edges,
                                      const std::vector<double> &lags, int n_classes)
    {
      const std::size_t n_bins = edges.size() - 1, n_lags = lags.size();
      std::vector<std::vector<Moments>> moments(n_bins, std::vector<Moments>(n_lags * n_classes));
      std::vector<double> mixing(n_bins, 0);
      std::vector<std::size_t> count(n_bins, 0);
      for (const Displacement &d : displacements)
        {
          const auto upper = std::upper_bound(edges.begin() + 1, edges.end() - 1, d.mixing_term);
          const auto b = static_cast<std::size_t>(upper - (edges.begin() + 1));
          mixing[b] += d.mixing_term;
          ++count[b];
          for (std::size_t j = 0; j < n_lags; ++j)
            {
              Moments &m = moments[b][j * n_classes + d.size_class];
              m.sum += d.normal[j];
              m.sum_of_squares += d.normal[j] * d.normal[j];
              ++m.count;
            }
        }
      std::vector<DiffusionBin> bins;
      for (std::size_t b = 0; b < n_bins; ++b)
        {
          DiffusionBin bin;
          bin.particles = count[b];
          if (count[b] < 2 + static_cast<std::size_t>(n_classes))
            continue;
          bin.mixing_term = mixing[b] / count[b];
          for (std::size_t j = 0; j < n_lags; ++j)
            {
              // The within-class variance, pooled over the classes.
              double squares = 0;
              std::size_t degrees = 0;
              for (int k = 0; k < n_classes; ++k)
                {
                  const Moments &m = moments[b][j * n_classes + k];
                  if (m.count < 2)
                    continue;
                  squares += m.sum_of_squares - m.sum * m.sum / m.count;
                  degrees += m.count - 1;
                }
              bin.variance.push_back(degrees ? squares / degrees : 0.0);
            }
          bin.diffusion = diffusion_of(lags, bin.variance);
          bins.push_back(std::move(bin));
        }
      return bins;
    }

    /// The least-squares slope of ln<dz'^2> on ln t, <dz'^2> pooled over
    /// the bins.
    double growth_exponent_of(const std::vector<DiffusionBin> &bins,
                              const std::vector<double> &lags)
    {
      if (lags.size() < 2)
        return std::numeric_limits<double>::quiet_NaN();
      std::vector<double> log_t, log_v;
      for (std::size_t j = 0; j < lags.size(); ++j)
        {
          double weighted = 0, particles = 0;
          for (const DiffusionBin &bin : bins)
            {
              weighted += bin.particles * bin.variance[j];
              particles += bin.particles;
            }
          if (!(weighted > 0))
            return std::numeric_limits<double>::quiet_NaN();
          log_t.push_back(std::log(lags[j]));
          log_v.push_back(std::log(weighted / particles));
        }
      // Half the slope of the line through (ln t, ln v) is what diffusion_of gives.
      return 2 * diffusion_of(log_t, log_v);
    }

    /// A = sum n_b g_b D_b / sum n_b g_b^2.
    double slope_of(const std::vector<DiffusionBin> &bins)
    {
      double gd = 0, gg = 0;
      for (const DiffusionBin &bin : bins)
        {
          gd += bin.particles * bin.mixing_term * bin.diffusion;
          gg += bin.particles * bin.mixing_term * bin.mixing_term;
        }
      if (!(gg > 0))
        throw std::runtime_error("no displacements in the flowing layer to fit A to");
      return gd / gg;
    }
  } // namespace

  DiffusionFit fit_diffusion_coefficient(const std::vector<DisplacementRecord> &records,
                                         const CoarseGrainedFields &average,
                                         const std::vector<double> &diameters,
                                         const std::array<double, 2> &direction,
                                         const FlowingLayerMask &mask, std::size_t n_bins)
  {
    if (records.empty())
      throw std::runtime_error("no displacement records (lagged snapshots) to fit A to");
    const std::vector<double> &lags = records.front().lags;
    for (const DisplacementRecord &record : records)
      if (record.lags.size() != lags.size() || record.lags.empty())
        throw std::runtime_error("every displacement record needs the same number of lags");
    const std::vector<bool> in_layer = mask.nodes(average);

    std::vector<std::vector<Displacement>> per_record;
    std::vector<Displacement> all;
    for (const DisplacementRecord &record : records)
      {
        per_record.push_back(displacements_of(record, in_layer, diameters, direction));
        all.insert(all.end(), per_record.back().begin(), per_record.back().end());
      }
    if (all.size() < n_bins * 4)
      throw std::runtime_error("too few particles in the flowing layer to fit A to (" +
                               std::to_string(all.size()) + ")");

    // Bins of equal numbers of particles in gammadot dbar^2.
    std::vector<double> sorted;
    for (const Displacement &d : all)
      sorted.push_back(d.mixing_term);
    std::sort(sorted.begin(), sorted.end());
    std::vector<double> edges{sorted.front()};
    for (std::size_t b = 1; b < n_bins; ++b)
      edges.push_back(sorted[b * sorted.size() / n_bins]);
    edges.push_back(sorted.back());

    // All records together at their mean lags: the DEM's differ by rounding
    // to whole steps only, imported dumps' by up to a tenth of a lag.
    DiffusionFit fit;
    fit.lags.assign(lags.size(), 0.0);
    for (const DisplacementRecord &record : records)
      for (std::size_t j = 0; j < lags.size(); ++j)
        fit.lags[j] += record.lags[j] / records.size();
    const std::vector<double> &mean_lags = fit.lags;
    fit.bins = bins_of(all, edges, mean_lags, average.n_classes);
    fit.coefficient.slope = slope_of(fit.bins);
    fit.growth_exponent = growth_exponent_of(fit.bins, mean_lags);
    for (const DiffusionBin &bin : fit.bins)
      fit.coefficient.points += bin.particles;
    // A record too thin in the layer to fill a bin gives no replica.
    if (records.size() >= 2)
      for (std::size_t r = 0; r < records.size(); ++r)
        {
          const auto bins = bins_of(per_record[r], edges, records[r].lags, average.n_classes);
          if (!bins.empty())
            fit.coefficient.replicas.push_back(slope_of(bins));
        }
    set_interval_from_replicas(fit.coefficient);
    return fit;
  }
} // namespace coupling
