#pragma once

#include <coupling/coarse_graining.h>
#include <coupling/kinematic_fit.h>

#include <Eigen/Core>

#include <array>
#include <cstddef>
#include <vector>

namespace coupling
{
  /// The particles of one snapshot and where they are a few short lags
  /// later (the same particle in the same row), with the snapshot's
  /// coarse-grained cross-section, whose mean flow the displacements are
  /// taken relative to.
  struct DisplacementRecord
  {
    CoarseGrainedFields fields;
    std::vector<Eigen::Vector3d> start; ///< [m]
    std::vector<int> size_class;
    std::vector<double> lags;                        ///< [s], increasing
    std::vector<std::vector<Eigen::Vector3d>> later; ///< the positions at each lag [m]
  };

  /// One bin of the flowing layer's particles, of about equal gammadot dbar^2:
  /// the variance of their displacement normal to the flow at each lag, and
  /// the diffusion coefficient D = (1/2) d<dz^2>/dt from it.
  struct DiffusionBin
  {
    double mixing_term = 0;       ///< the bin's mean gammadot dbar^2 [m^2/s]
    std::size_t particles = 0;    ///< in the bin, all classes
    std::vector<double> variance; ///< <dz'^2> at each lag [m^2]
    double diffusion = 0;         ///< D [m^2/s]
  };

  /// The kinematic estimate of A in D = A gammadot dbar^2: the slope of the
  /// bins' D on their gammadot dbar^2 through the origin, and its 95 %
  /// interval from the same fit to each record alone.
  struct DiffusionFit
  {
    SlopeFit coefficient;           ///< A
    std::vector<double> lags;       ///< [s], of the first record
    std::vector<DiffusionBin> bins; ///< of all records together
    /// d ln<dz'^2> / d ln t of the bins' pooled variance over the lags: 1
    /// where the spreading is diffusive, 2 where it is still ballistic (NaN
    /// with one lag).
    double growth_exponent = 0;
  };

  /// Fits A to @p records. A particle counts where it starts in the flowing
  /// layer of @p average (@p mask). Its displacement normal to the flow over
  /// a lag t,
  ///   dz' = (x(t) - x(0)) . e - (u(x(0)) + u(x(t))) . e t / 2,
  /// subtracts the mean flow u (the volume-averaged velocity of the record's
  /// fields, interpolated) by the trapezoidal rule. Variances are taken
  /// within each size class and pooled, so that the classes' segregation
  /// drifts do not count as spread. Each bin's D is half the slope of a line
  /// fitted to its variances against the lag, whose intercept takes a
  /// constant offset (noise in the positions, a short ballistic start) once
  /// the spreading is diffusive, <dz'^2> = c + 2 D t; with one lag,
  /// D = <dz'^2> / (2 t). Where it is not yet (growth_exponent above 1), the
  /// slope is the spreading rate over these lags.
  /// gammadot and dbar = sum_k c_k d_k are the record's fields at the start.
  DiffusionFit fit_diffusion_coefficient(const std::vector<DisplacementRecord> &records,
                                         const CoarseGrainedFields &average,
                                         const std::vector<double> &diameters,
                                         const std::array<double, 2> &direction,
                                         const FlowingLayerMask &mask = {}, std::size_t n_bins = 8);
} // namespace coupling
