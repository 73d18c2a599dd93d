#include <continuum/flowing_layer.h>

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace continuum
{
  FlowingLayer::FlowingLayer(double drum_radius, const dealii::Tensor<1, 2> &normal, double offset,
                             double angular_velocity, double layer_thickness)
      : radius(drum_radius)
      , offset(offset)
      , omega(angular_velocity)
      , delta_0(layer_thickness)
      , half_length(std::sqrt(std::max(0.0, drum_radius * drum_radius - offset * offset)))
      , normal(normal / normal.norm())
      , tangent({this->normal[1], -this->normal[0]})
  {
    if (!(drum_radius > 0) || !(std::abs(offset) < drum_radius) || !(layer_thickness > 0))
      throw std::invalid_argument("FlowingLayer: needs R > 0, |d| < R and delta_0 > 0");
  }

  double FlowingLayer::thickness(double x) const
  {
    const double along = 1 - x * x / (half_length * half_length);
    if (!(along > 0))
      return 0;
    const double depth = offset + std::sqrt(std::max(0.0, radius * radius - x * x));
    return std::min(delta_0 * std::sqrt(along), depth);
  }

  double FlowingLayer::nominal_shear_rate() const
  {
    return std::abs(omega) * half_length * half_length / (delta_0 * delta_0);
  }

  void FlowingLayer::evaluate(const dealii::Point<2> &p, double &psi,
                              dealii::Tensor<1, 2> &gradient) const
  {
    const double x = p * tangent;
    const double s = p * normal - offset;
    const double delta = thickness(x);
    if (!(delta > 0) || s < -delta)
      {
        // Solid-body rotation: psi = Omega (|p|^2 - R^2) / 2.
        psi = 0.5 * omega * (p.norm_square() - radius * radius);
        gradient = omega * p;
        return;
      }
    // d delta / dx, of the square-root profile or of the bed's depth where
    // that caps it.
    const double profile = delta_0 * std::sqrt(1 - x * x / (half_length * half_length));
    const double slope = delta < profile
                             ? -x / std::sqrt(radius * radius - x * x)
                             : -delta_0 * delta_0 * x / (half_length * half_length * profile);
    // psi at the layer's base, x^2 + (d - delta)^2 from the axis.
    const double base =
        0.5 * omega * (x * x + (offset - delta) * (offset - delta) - radius * radius);
    const double base_x = omega * (x - (offset - delta) * slope);
    const double xi = 1 + s / delta;
    const double shape = 1 - xi * xi;
    const double shape_s = -2 * xi / delta;
    const double shape_x = 2 * xi * s * slope / (delta * delta);
    psi = base * shape;
    gradient = (base_x * shape + base * shape_x) * tangent + base * shape_s * normal;
  }

  double FlowingLayer::stream_function(const dealii::Point<2> &p) const
  {
    double psi;
    dealii::Tensor<1, 2> gradient;
    evaluate(p, psi, gradient);
    return psi;
  }

  dealii::Tensor<1, 2> FlowingLayer::velocity(const dealii::Point<2> &p) const
  {
    double psi;
    dealii::Tensor<1, 2> gradient;
    evaluate(p, psi, gradient);
    return dealii::Tensor<1, 2>({gradient[1], -gradient[0]});
  }

  double FlowingLayer::shear_rate(const dealii::Point<2> &p) const
  {
    const double x = p * tangent;
    const double s = p * normal - offset;
    const double delta = thickness(x);
    if (!(delta > 0) || s < -delta)
      return 0;
    // u along the surface is d psi / ds = -2 B (1 + s/delta) / delta.
    const double base =
        0.5 * omega * (x * x + (offset - delta) * (offset - delta) - radius * radius);
    return 2 * std::abs(base) / (delta * delta);
  }
} // namespace continuum
