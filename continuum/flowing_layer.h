#pragma once

#include <deal.II/base/function.h>
#include <deal.II/base/point.h>
#include <deal.II/base/tensor.h>

namespace continuum
{
  /// The analytic kinematics of a rolling bed (docs/continuum.md, "Analytic
  /// flowing-layer kinematics"; after Khakhar et al. as used by Schlick et al.,
  /// JFM 765 (2015) 632), in the drum's cross-section (deal.II's x, y are the
  /// lab's x, z), for when that is all a scene needs.
  ///
  /// The bed is the part of the disk |p| < R below the free surface
  /// p . n = d. With x along the surface (p = d n + x tau + s n, tau =
  /// (n_z, -n_x)) and s < 0 below it, a flowing layer of thickness
  ///   delta(x) = delta_0 sqrt(1 - x^2 / L^2),  L^2 = R^2 - d^2,
  /// (capped at the bed's depth there) carries back down the slope what the
  /// bed in solid-body rotation Omega below it brings up. The velocity is the
  /// curl of a stream function, u = (d psi / dz, -d psi / dx), so that it is
  /// divergence-free:
  ///   below the layer  psi = Omega (|p|^2 - R^2) / 2   (rotation at Omega about +y),
  ///   in the layer     psi = B(x) (1 - (1 + s/delta)^2),  B(x) = psi at the layer's base,
  /// continuous at the base and zero on the drum wall and on the surface, so
  /// that nothing crosses the bed's boundary. In the layer the velocity along
  /// the surface is linear in depth, 2 u_bar (1 + s/delta) with u_bar delta =
  /// |B| (Khakhar's u_bar delta = Omega (L^2 - x^2) / 2 but for the layer's
  /// own depth in B), and its shear rate 2 |B| / delta^2 is near the model's
  /// uniform Omega L^2 / delta_0^2.
  class FlowingLayer
  {
  public:
    /// @p normal: the surface's unit normal out of the bed; @p offset: d;
    /// @p angular_velocity: Omega [rad/s] about +y (the DEM's sign).
    FlowingLayer(double drum_radius, const dealii::Tensor<1, 2> &normal, double offset,
                 double angular_velocity, double layer_thickness);

    double stream_function(const dealii::Point<2> &p) const;
    dealii::Tensor<1, 2> velocity(const dealii::Point<2> &p) const;
    /// |d u_x / d s| in the layer, 0 in the solid-body region [1/s].
    double shear_rate(const dealii::Point<2> &p) const;
    /// The layer's thickness at x along the surface, capped at the bed's depth.
    double thickness(double x) const;
    /// The model's uniform shear rate Omega L^2 / delta_0^2.
    double nominal_shear_rate() const;

  private:
    /// psi and its gradient at p.
    void evaluate(const dealii::Point<2> &p, double &psi, dealii::Tensor<1, 2> &gradient) const;

    double radius, offset, omega, delta_0, half_length;
    dealii::Tensor<1, 2> normal, tangent;
  };

  /// A FlowingLayer's stream function or shear rate as a deal.II Function of
  /// the 2-D cross-section (x, z) or of the 3-D bed (x, y, z), where it does
  /// not depend on y: the kinematics of a SegregationProblem.
  template <int dim>
  class FlowingLayerField : public dealii::Function<dim>
  {
  public:
    enum Quantity
    {
      stream_function,
      shear_rate
    };

    FlowingLayerField(const FlowingLayer &layer, Quantity quantity)
        : layer(layer)
        , quantity(quantity)
    {
    }

    double value(const dealii::Point<dim> &p, unsigned int = 0) const override
    {
      const dealii::Point<2> section(p[0], p[dim - 1]);
      return quantity == stream_function ? layer.stream_function(section)
                                         : layer.shear_rate(section);
    }

  private:
    const FlowingLayer &layer;
    Quantity quantity;
  };
} // namespace continuum
