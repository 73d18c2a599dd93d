#pragma once

#include <coupling/coarse_graining.h>

#include <continuum/segregation_problem.h>

#include <array>
#include <cstddef>
#include <vector>

namespace coupling
{
  /// One point of the segregation-velocity regression: at a node of the
  /// flowing layer, class k's velocity relative to the volume-averaged one
  /// along e, w_k = (u_k - u) . e, against the closure's shear term
  ///   x_k = gammadot sum_j (s_kj / S) c_j,
  /// ln(d_k) - sum_j c_j ln(d_j) = ln(d_k / dbar) corrected (polydisperse),
  /// +-(1 - c_k) (bidisperse, + for the large class), so that w_k = S x_k.
  struct SegregationSample
  {
    int size_class;
    double shear_term;           ///< x_k [1/s]
    double segregation_velocity; ///< w_k [m/s], the diffusive velocity taken out
    double weight;               ///< nu_k: classes present in small numbers count less
    double diffusive_velocity;   ///< -D grad(c_k) . e / c_k [m/s] (ModelDiffusion)
  };

  /// A slope through the origin, y = slope x, weighted least squares, with
  /// its 95 % confidence interval from the spread of the same fit to each
  /// sample (snapshot) in turn: the nodes of one field are correlated over
  /// the kernel's width, so their own residuals would understate it.
  struct SlopeFit
  {
    double slope = 0;
    double low = 0, high = 0;     ///< the 95 % interval
    std::size_t points = 0;       ///< behind the slope
    std::vector<double> replicas; ///< the slope of each sample, in time order
  };

  /// Sets @p fit's interval from its replicas, which may be correlated in
  /// time: batch means of floor(sqrt(n)) consecutive replicas, Student's t
  /// on the standard error of the batches' mean, about the slope; a point
  /// interval with fewer than two batches.
  void set_interval_from_replicas(SlopeFit &fit);

  /// Where the kinematic fit looks: the flowing layer, nodes of the dense
  /// bed whose mean shear rate exceeds a fraction of its largest value.
  struct FlowingLayerMask
  {
    /// Of the 99th percentile of gammadot over the bed.
    double shear_fraction = 0.2;
    /// Of the 95th percentile of nu: below it, the dilute edge of the bed.
    double volume_fraction_fraction = 0.5;

    std::vector<bool> nodes(const CoarseGrainedFields &average) const;
  };

  /// The model's diffusion, D = A gammadot dbar^2 with dbar = sum_j c_j d_j.
  /// In the model class k moves relative to the mixture at
  ///   u_k - u = w_k e - D grad(c_k) / c_k,
  /// so the segregation velocity is the measured relative velocity plus the
  /// diffusive part D grad(c_k) . e / c_k: without it, S is biased towards
  /// zero wherever the layer is segregated (in a steady balance, where every
  /// class's flux vanishes, the measured relative velocities are zero for
  /// any S). A = 0 subtracts nothing.
  struct ModelDiffusion
  {
    double coefficient = 0;        ///< A [1]
    std::vector<double> diameters; ///< d_k [m]
  };

  /// A node of the flowing layer: gammadot, and per class c_k, nu_k, the
  /// measured velocity relative to the volume-averaged one along e,
  /// (u_k - u) . e, its diffusive part -D grad(c_k) . e / c_k, and the
  /// segregation velocity w_k, their difference.
  struct LayerNode
  {
    double shear_rate = 0;
    std::vector<double> concentration, volume_fraction;
    std::vector<double> relative_velocity, diffusive_velocity, segregation_velocity;
  };

  /// The nodes @p in_layer of @p fields (a cross-section: its gradients are
  /// central differences on the grid, one-sided next to nodes without
  /// particles), e = @p direction in the cross-section's (x, z); the
  /// velocities are 0 where class k is absent (nu_k = 0).
  std::vector<LayerNode> layer_nodes(const CoarseGrainedFields &fields,
                                     const std::vector<bool> &in_layer,
                                     const std::array<double, 2> &direction,
                                     const ModelDiffusion &diffusion);

  /// The samples of @p fields at the nodes @p in_layer, e = @p direction in
  /// the cross-section's (x, z).
  std::vector<SegregationSample>
  segregation_samples(const CoarseGrainedFields &fields, const std::vector<bool> &in_layer,
                      const std::vector<double> &diameters, continuum::SegregationClosure closure,
                      const std::array<double, 2> &direction, double diffusion_coefficient);

  /// The weighted least-squares slope of w on x through the origin.
  double slope_through_origin(const std::vector<SegregationSample> &samples);

  /// The kinematic estimate of S [m] from the time-averaged cross-section
  /// and its snapshots (which give the interval), in the layer of the average.
  /// @p diffusion_coefficient is the model's A, whose diffusive velocity
  /// is added back to the measured one (ModelDiffusion).
  SlopeFit fit_segregation_length(const CoarseGrainedFields &average,
                                  const std::vector<CoarseGrainedFields> &snapshots,
                                  const std::vector<double> &diameters,
                                  continuum::SegregationClosure closure,
                                  const std::array<double, 2> &direction,
                                  double diffusion_coefficient, const FlowingLayerMask &mask = {});

  /// The per-class closure's profile, w_k = gammadot (sigma_k - sum_j c_j
  /// sigma_j), fitted class by class: sigma_k [m], the smallest class's 0
  /// (only differences count), each with its 95 % interval from the
  /// snapshots; and S = (sigma_last - sigma_first) / ln(d_last / d_first),
  /// the S the per-class closure takes, with its interval.
  struct ProfileFit
  {
    std::vector<SlopeFit> lengths; ///< sigma_k and its interval
    SlopeFit segregation_length;   ///< S
  };

  /// The least-squares sigma_k (weights nu_k, as the slope fit's) at
  /// @p nodes; throws where the layer holds too few classes to fix them.
  std::vector<double> class_segregation_lengths(const std::vector<LayerNode> &nodes);

  /// The profile of the time-averaged cross-section's layer, and of each
  /// snapshot in the same layer for the intervals.
  ProfileFit fit_class_profile(const CoarseGrainedFields &average,
                               const std::vector<CoarseGrainedFields> &snapshots,
                               const std::vector<double> &diameters,
                               const std::array<double, 2> &direction, double diffusion_coefficient,
                               const FlowingLayerMask &mask = {});

  /// The two-sided 95 % quantile of Student's t with @p degrees degrees of
  /// freedom: tabulated to 10, the Cornish-Fisher expansion about the
  /// normal beyond (within 2e-4 relative there).
  double student_t_95(std::size_t degrees);
} // namespace coupling
