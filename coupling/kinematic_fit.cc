#include <coupling/kinematic_fit.h>

#include <Eigen/Cholesky>
#include <Eigen/Core>

#include <algorithm>
#include <cmath>
#include <numeric>
#include <stdexcept>

namespace coupling
{
  namespace
  {
    double percentile(std::vector<double> values, double fraction)
    {
      if (values.empty())
        return 0;
      std::sort(values.begin(), values.end());
      return values[static_cast<std::size_t>(fraction * double(values.size() - 1))];
    }

    /// dc_k/dx_a at @p node of a 2-D grid: central differences, one-sided
    /// where a neighbour holds no particles (the bed's edges), 0 where
    /// neither does.
    double concentration_derivative(const CoarseGrainedFields &fields, std::size_t node, int k,
                                    int a)
    {
      const std::size_t n1 = fields.grid.n[1];
      const std::size_t index = a == 0 ? node / n1 : node % n1;
      const std::size_t stride = a == 0 ? n1 : 1;
      const double h = fields.grid.spacing;
      const bool before = index > 0 && fields.volume_fraction[node - stride] > 0;
      const bool after = index + 1 < fields.grid.n[a] && fields.volume_fraction[node + stride] > 0;
      const auto c = [&](std::size_t m) { return fields.concentration(m, k); };
      if (before && after)
        return (c(node + stride) - c(node - stride)) / (2 * h);
      if (after)
        return (c(node + stride) - c(node)) / h;
      if (before)
        return (c(node) - c(node - stride)) / h;
      return 0;
    }
  } // namespace

  std::vector<bool> FlowingLayerMask::nodes(const CoarseGrainedFields &average) const
  {
    const std::size_t n = average.grid.n_nodes();
    const double dense = volume_fraction_fraction * percentile(average.volume_fraction, 0.95);
    std::vector<double> bed_shear;
    for (std::size_t node = 0; node < n; ++node)
      if (average.volume_fraction[node] > dense)
        bed_shear.push_back(average.shear_rate[node]);
    const double fast = shear_fraction * percentile(bed_shear, 0.99);
    std::vector<bool> in_layer(n, false);
    for (std::size_t node = 0; node < n; ++node)
      in_layer[node] = average.volume_fraction[node] > dense && average.shear_rate[node] > fast;
    return in_layer;
  }

  std::vector<LayerNode> layer_nodes(const CoarseGrainedFields &fields,
                                     const std::vector<bool> &in_layer,
                                     const std::array<double, 2> &direction,
                                     const ModelDiffusion &diffusion)
  {
    if (fields.class_volume_flux.empty())
      throw std::runtime_error("the coarse-grained fields have no class velocities "
                               "(velocity_class_k): coarse-grain the snapshots again");
    const int n_classes = fields.n_classes;
    const bool diffusive = diffusion.coefficient > 0;
    if (diffusive &&
        (fields.grid.dimension() != 2 || static_cast<int>(diffusion.diameters.size()) != n_classes))
      throw std::invalid_argument("the diffusive velocity needs a cross-section's 2-D grid and "
                                  "one diameter per class");
    // The cross-section's velocity components are the lab's x and z.
    auto along_e = [&](auto velocity) {
      return direction[0] * velocity(0) + direction[1] * velocity(2);
    };
    std::vector<LayerNode> nodes;
    for (std::size_t node = 0; node < fields.grid.n_nodes(); ++node)
      {
        if (!in_layer[node])
          continue;
        LayerNode layer{fields.shear_rate[node], {}, {}, {}, {}, {}};
        const double mixture =
            along_e([&](int a) { return fields.volume_averaged_velocity(node, a); });
        double mean_diameter = 0;
        for (int k = 0; k < n_classes && diffusive; ++k)
          mean_diameter += fields.concentration(node, k) * diffusion.diameters[k];
        const double d = diffusion.coefficient * fields.shear_rate[node] * mean_diameter *
                         mean_diameter; // D [m^2/s]
        for (int k = 0; k < n_classes; ++k)
          {
            const double nu_k = fields.class_volume_fraction[node * n_classes + k];
            const double c_k = fields.concentration(node, k);
            layer.concentration.push_back(c_k);
            layer.volume_fraction.push_back(nu_k);
            const double relative =
                nu_k > 0
                    ? along_e([&](int a) { return fields.class_velocity(node, k, a); }) - mixture
                    : 0.0;
            const double along_e_of_gradient =
                diffusive && c_k > 0
                    ? direction[0] * concentration_derivative(fields, node, k, 0) +
                          direction[1] * concentration_derivative(fields, node, k, 1)
                    : 0.0;
            const double diffusive_velocity = c_k > 0 ? -d * along_e_of_gradient / c_k : 0.0;
            layer.relative_velocity.push_back(relative);
            layer.diffusive_velocity.push_back(diffusive_velocity);
            layer.segregation_velocity.push_back(relative - diffusive_velocity);
          }
        nodes.push_back(std::move(layer));
      }
    return nodes;
  }

  std::vector<SegregationSample>
  segregation_samples(const CoarseGrainedFields &fields, const std::vector<bool> &in_layer,
                      const std::vector<double> &diameters, continuum::SegregationClosure closure,
                      const std::array<double, 2> &direction, double diffusion_coefficient)
  {
    const int n_classes = fields.n_classes;
    if (static_cast<int>(diameters.size()) != n_classes)
      throw std::invalid_argument("one diameter per size class");
    if (closure == continuum::SegregationClosure::bidisperse && n_classes != 2)
      throw std::invalid_argument("the bidisperse closure needs two classes");
    std::vector<SegregationSample> samples;
    for (const LayerNode &node :
         layer_nodes(fields, in_layer, direction, {diffusion_coefficient, diameters}))
      {
        double mean_log_diameter = 0;
        for (int k = 0; k < n_classes; ++k)
          mean_log_diameter += node.concentration[k] * std::log(diameters[k]);
        for (int k = 0; k < n_classes; ++k)
          {
            if (!(node.volume_fraction[k] > 0))
              continue;
            const double closure_term = closure == continuum::SegregationClosure::bidisperse
                                            ? (k == 1 ? 1.0 : -1.0) * (1 - node.concentration[k])
                                            : std::log(diameters[k]) - mean_log_diameter;
            samples.push_back({k, node.shear_rate * closure_term, node.segregation_velocity[k],
                               node.volume_fraction[k], node.diffusive_velocity[k]});
          }
      }
    return samples;
  }

  double slope_through_origin(const std::vector<SegregationSample> &samples)
  {
    double xy = 0, xx = 0;
    for (const SegregationSample &s : samples)
      {
        xy += s.weight * s.shear_term * s.segregation_velocity;
        xx += s.weight * s.shear_term * s.shear_term;
      }
    if (!(xx > 0))
      throw std::runtime_error("no segregation samples in the flowing layer to fit S to");
    return xy / xx;
  }

  SlopeFit fit_segregation_length(const CoarseGrainedFields &average,
                                  const std::vector<CoarseGrainedFields> &snapshots,
                                  const std::vector<double> &diameters,
                                  continuum::SegregationClosure closure,
                                  const std::array<double, 2> &direction,
                                  double diffusion_coefficient, const FlowingLayerMask &mask)
  {
    const std::vector<bool> in_layer = mask.nodes(average);
    const auto samples = segregation_samples(average, in_layer, diameters, closure, direction,
                                             diffusion_coefficient);
    SlopeFit fit;
    fit.slope = slope_through_origin(samples);
    fit.points = samples.size();
    for (const CoarseGrainedFields &snapshot : snapshots)
      fit.replicas.push_back(slope_through_origin(segregation_samples(
          snapshot, in_layer, diameters, closure, direction, diffusion_coefficient)));
    set_interval_from_replicas(fit);
    return fit;
  }

  std::vector<double> class_segregation_lengths(const std::vector<LayerNode> &nodes)
  {
    if (nodes.empty())
      throw std::runtime_error("no nodes in the flowing layer to fit the class profile to");
    // w_k = gammadot (sigma_k - sum_j c_j sigma_j) is linear in sigma_1 ...
    // sigma_{n-1} (sigma_0 = 0): the row of w_k is gammadot (delta_km - c_m).
    const int n = static_cast<int>(nodes.front().concentration.size());
    Eigen::MatrixXd normal = Eigen::MatrixXd::Zero(n - 1, n - 1);
    Eigen::VectorXd right = Eigen::VectorXd::Zero(n - 1);
    Eigen::VectorXd row(n - 1);
    for (const LayerNode &node : nodes)
      for (int k = 0; k < n; ++k)
        {
          const double weight = node.volume_fraction[k];
          if (!(weight > 0))
            continue;
          for (int m = 1; m < n; ++m)
            row[m - 1] = node.shear_rate * ((k == m ? 1.0 : 0.0) - node.concentration[m]);
          normal += weight * row * row.transpose();
          right += weight * node.segregation_velocity[k] * row;
        }
    const Eigen::LDLT<Eigen::MatrixXd> factors(normal);
    if (factors.info() != Eigen::Success || !(factors.vectorD().minCoeff() > 0))
      throw std::runtime_error("the flowing layer does not fix every class's segregation "
                               "length (a class absent, or no shear)");
    const Eigen::VectorXd sigma = factors.solve(right);
    std::vector<double> lengths{0.0};
    for (int m = 0; m < n - 1; ++m)
      lengths.push_back(sigma[m]);
    return lengths;
  }

  ProfileFit fit_class_profile(const CoarseGrainedFields &average,
                               const std::vector<CoarseGrainedFields> &snapshots,
                               const std::vector<double> &diameters,
                               const std::array<double, 2> &direction, double diffusion_coefficient,
                               const FlowingLayerMask &mask)
  {
    const std::size_t n = diameters.size();
    if (n < 2 || static_cast<std::size_t>(average.n_classes) != n)
      throw std::invalid_argument("one diameter per size class, two classes at least");
    const double log_span = std::log(diameters.back() / diameters.front());
    const std::vector<bool> in_layer = mask.nodes(average);
    const ModelDiffusion diffusion{diffusion_coefficient, diameters};
    const auto nodes = layer_nodes(average, in_layer, direction, diffusion);
    ProfileFit fit;
    fit.lengths.resize(n);
    const auto set_slopes = [&](const std::vector<double> &sigma, auto &&set) {
      for (std::size_t k = 0; k < n; ++k)
        set(fit.lengths[k], sigma[k]);
      set(fit.segregation_length, (sigma.back() - sigma.front()) / log_span);
    };
    set_slopes(class_segregation_lengths(nodes), [&](SlopeFit &f, double value) {
      f.slope = value;
      f.points = nodes.size();
    });
    for (const CoarseGrainedFields &snapshot : snapshots)
      set_slopes(class_segregation_lengths(layer_nodes(snapshot, in_layer, direction, diffusion)),
                 [](SlopeFit &f, double value) { f.replicas.push_back(value); });
    for (SlopeFit &f : fit.lengths)
      set_interval_from_replicas(f);
    set_interval_from_replicas(fit.segregation_length);
    return fit;
  }

  void set_interval_from_replicas(SlopeFit &fit)
  {
    fit.low = fit.high = fit.slope;
    const std::size_t n = fit.replicas.size();
    const auto size = static_cast<std::size_t>(std::sqrt(double(n)));
    const std::size_t batches = size > 0 ? n / size : 0;
    if (batches < 2)
      return;
    // Batch means: consecutive replicas (snapshots a fraction of a rotation
    // apart see the same avalanches) averaged in batches of floor(sqrt(n)),
    // whose means are close to independent; the earliest n mod size left out.
    std::vector<double> means(batches, 0.0);
    const std::size_t first = n - batches * size;
    for (std::size_t b = 0; b < batches; ++b)
      for (std::size_t i = 0; i < size; ++i)
        means[b] += fit.replicas[first + b * size + i] / size;
    const double mean = std::accumulate(means.begin(), means.end(), 0.0) / batches;
    double variance = 0;
    for (const double m : means)
      variance += (m - mean) * (m - mean) / (batches - 1);
    const double half_width = student_t_95(batches - 1) * std::sqrt(variance / batches);
    fit.low = fit.slope - half_width;
    fit.high = fit.slope + half_width;
  }

  double student_t_95(std::size_t degrees)
  {
    static constexpr std::array<double, 10> table{
        {12.7062, 4.30265, 3.18245, 2.77645, 2.57058, 2.44691, 2.36462, 2.30600, 2.26216, 2.22814}};
    if (degrees == 0)
      throw std::invalid_argument("Student's t needs at least one degree of freedom");
    if (degrees <= table.size())
      return table[degrees - 1];
    const double z = 1.959963984540054, v = double(degrees);
    const double z3 = z * z * z, z5 = z3 * z * z, z7 = z5 * z * z;
    return z + (z3 + z) / (4 * v) + (5 * z5 + 16 * z3 + 3 * z) / (96 * v * v) +
           (3 * z7 + 19 * z5 + 17 * z3 - 15 * z) / (384 * v * v * v);
  }
} // namespace coupling
