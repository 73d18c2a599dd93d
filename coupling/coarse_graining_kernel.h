#pragma once

#include <Eigen/Core>

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace coupling
{
  /// The coarse-graining functions of docs/coarse_graining.md, "Kernels".
  enum class KernelType
  {
    gaussian, ///< exp(-r^2 / 2w^2), cut off at 3w and normalised on that support
    lucy      ///< (1 + 3r/c)(1 - r/c)^3 for r < c, c = 2w (MercuryCG's convention)
  };

  /// A coarse-graining kernel phi of width w in @p dim dimensions, with
  /// integral 1 over its support: a field on a grid of @p dim dimensions is
  /// sum_i q_i phi(x - x_i), with x and x_i in those coordinates (x, z for the
  /// cross-section averaged over y, whose length then divides the field).
  ///
  /// The truncated Gaussian is normalised on its truncated support, so that
  /// mass is conserved exactly; it jumps by exp(-4.5) = 1 % of its peak at
  /// the cutoff, which limits the accuracy of grid quadrature. The Lucy
  /// polynomial is smooth at its cutoff (value and slope vanish).
  template <int dim>
  class Kernel
  {
  public:
    using Point = Eigen::Matrix<double, dim, 1>;

    Kernel(KernelType type, double width)
        : type(type)
        , width(width)
        , reach(type == KernelType::gaussian ? 3 * width : 2 * width)
        , scale(1 / normalisation(type, width, reach))
    {
      if (!(width > 0))
        throw std::invalid_argument("coarse-graining kernel: the width must be positive");
    }

    /// The distance beyond which phi vanishes.
    double cutoff() const { return reach; }

    /// phi at @p distance from the particle.
    double operator()(double distance) const
    {
      if (distance >= reach)
        return 0;
      if (type == KernelType::gaussian)
        return scale * std::exp(-0.5 * distance * distance / (width * width));
      const double u = distance / reach;
      const double rest = 1 - u;
      return scale * (1 + 3 * u) * rest * rest * rest;
    }

    /// psi = integral over s in [0, 1] of phi(x - x_i + s l), the kernel
    /// along the branch l = x_i - x_j from particle i to particle j, which
    /// spreads a contact's l (x) f over the line between the two centres
    /// (Weinhart et al., Granular Matter 14 (2012) 289). Gauss-Legendre
    /// quadrature in pieces no longer than w/2, 4 points each: for the Lucy
    /// kernel an error below 3e-6 of its peak, 1e-5 where the branch passes
    /// through x (the kernel's |x|^3 cusp; the test measures both); zero
    /// where the whole branch lies beyond the cutoff.
    double line_integral(const Point &x, const Point &x_i, const Point &branch) const
    {
      const Point start = x - x_i;
      const double length_squared = branch.squaredNorm();
      const double along =
          length_squared > 0 ? std::clamp(-start.dot(branch) / length_squared, 0.0, 1.0) : 0.0;
      if ((start + along * branch).squaredNorm() >= reach * reach)
        return 0;
      const int pieces =
          std::max(1, static_cast<int>(std::ceil(2 * std::sqrt(length_squared) / width)));
      // 4-point Gauss-Legendre nodes and weights on [0, 1].
      constexpr double node[4] = {0.0694318442029737, 0.3300094782075719, 0.6699905217924281,
                                  0.9305681557970263};
      constexpr double weight[4] = {0.1739274225687269, 0.3260725774312731, 0.3260725774312731,
                                    0.1739274225687269};
      double sum = 0;
      for (int p = 0; p < pieces; ++p)
        for (int q = 0; q < 4; ++q)
          {
            const double s = (p + node[q]) / pieces;
            sum += weight[q] * (*this)((start + s * branch).norm());
          }
      return sum / pieces;
    }

  private:
    /// The integral of the unnormalised kernel over its support in dim dimensions.
    static double normalisation(KernelType type, double w, double c)
    {
      if (type == KernelType::lucy)
        // The integral of (1 + 3u)(1 - u)^3 u^(dim-1) over [0, 1] times the
        // surface of the unit sphere, times c^dim: 2 * 2/5, 2 pi * 1/10,
        // 4 pi * 4/105 (so phi(0) = 5/4c, 5/(pi c^2), 105/(16 pi c^3)).
        return dim == 1 ? 0.8 * c : dim == 2 ? M_PI / 5 * c * c : 16 * M_PI / 105 * c * c * c;
      const double a = 3 / std::sqrt(2.0); // the cutoff in units of sqrt(2) w
      if (dim == 1)
        return std::sqrt(2 * M_PI) * w * std::erf(a);
      if (dim == 2)
        return 2 * M_PI * w * w * (1 - std::exp(-4.5));
      return std::pow(2 * M_PI, 1.5) * w * w * w *
             (std::erf(a) - std::sqrt(2 / M_PI) * 3 * std::exp(-4.5));
    }

    KernelType type;
    double width;
    double reach;
    double scale;
  };
} // namespace coupling
