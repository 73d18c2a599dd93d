#pragma once

// Problems shared by the serial and the MPI tests of the segregation solver:
// a manufactured steady solution on the unit square or cube, and a drum's bed
// with the analytic flowing layer.

#include <continuum/flowing_layer.h>
#include <continuum/segregation_problem.h>
#include <coupling/bed_mesh.h>

#include <deal.II/base/function.h>
#include <deal.II/grid/grid_generator.h>

#include <cmath>
#include <memory>
#include <vector>

namespace segregation_test
{
  using namespace dealii;

  /// c = 1/2 + 1/4 prod_i cos(pi x_i) on the unit square or cube: no
  /// gradient through the boundary.
  template <int dim>
  class ManufacturedConcentration : public Function<dim>
  {
  public:
    double value(const Point<dim> &p, unsigned int = 0) const override
    {
      double product = 0.25;
      for (unsigned int i = 0; i < dim; ++i)
        product *= std::cos(M_PI * p[i]);
      return 0.5 + product;
    }
  };

  /// psi = sin^2(pi x) sin^2(pi z) / pi (z is the last coordinate): zero on
  /// the boundary, so that u = e_y x grad psi does not cross it.
  template <int dim>
  class ManufacturedStreamFunction : public Function<dim>
  {
  public:
    double value(const Point<dim> &p, unsigned int = 0) const override
    {
      return std::pow(std::sin(M_PI * p[0]) * std::sin(M_PI * p[dim - 1]), 2) / M_PI;
    }
  };

  /// s = u . grad c - D laplace c for the two functions above (div u = 0).
  template <int dim>
  class ManufacturedSource : public Function<dim>
  {
  public:
    explicit ManufacturedSource(double diffusivity)
        : diffusivity(diffusivity)
    {
    }

    double value(const Point<dim> &p, unsigned int = 0) const override
    {
      const double x = p[0], z = p[dim - 1];
      Tensor<1, dim> u;
      u[0] = std::pow(std::sin(M_PI * x), 2) * std::sin(2 * M_PI * z);
      u[dim - 1] = -std::sin(2 * M_PI * x) * std::pow(std::sin(M_PI * z), 2);
      Tensor<1, dim> gradient;
      for (unsigned int i = 0; i < dim; ++i)
        {
          gradient[i] = -0.25 * M_PI * std::sin(M_PI * p[i]);
          for (unsigned int j = 0; j < dim; ++j)
            if (j != i)
              gradient[i] *= std::cos(M_PI * p[j]);
        }
      const double laplacian =
          -dim * M_PI * M_PI * (ManufacturedConcentration<dim>().value(p) - 0.5);
      return u * gradient - diffusivity * laplacian;
    }

  private:
    double diffusivity;
  };

  /// A bed in a drum of radius 0.1 m turning at 1 rad/s, filled to 37 % (the
  /// surface 0.2 R below the axis at 30 degrees), with a flowing layer of
  /// 0.15 of its half-length, and the kinematics it gives.
  struct DrumBed
  {
    static constexpr double radius = 0.1, omega = 1.0;
    coupling::BedRegion bed;
    continuum::FlowingLayer layer;
    continuum::FlowingLayerField<2> stream_function, shear_rate;

    DrumBed()
        : bed{radius, Point<2>(std::sin(M_PI / 6), std::cos(M_PI / 6)), -0.2 * radius}
        , layer(radius, Tensor<1, 2>(bed.normal), bed.offset, omega,
                0.15 * std::sqrt(radius * radius - bed.offset * bed.offset))
        , stream_function(layer, continuum::FlowingLayerField<2>::stream_function)
        , shear_rate(layer, continuum::FlowingLayerField<2>::shear_rate)
    {
    }

    continuum::Kinematics<2> kinematics() const
    {
      continuum::Kinematics<2> k;
      k.stream_function = &stream_function;
      k.shear_rate = &shear_rate;
      k.surface_normal = Tensor<1, 2>(bed.normal);
      return k;
    }

    /// The bed's mesh, and @p layer_levels more refinements of the cells
    /// with a vertex in the flowing layer (a mesh with hanging nodes).
    std::function<void(Triangulation<2> &)> mesh(unsigned int refinements,
                                                 unsigned int layer_levels = 0) const
    {
      return [this, refinements, layer_levels](Triangulation<2> &t) {
        coupling::make_bed_mesh(bed, refinements, t);
        for (unsigned int level = 0; level < layer_levels; ++level)
          {
            for (const auto &cell : t.active_cell_iterators())
              for (const unsigned int v : cell->vertex_indices())
                if (layer.shear_rate(cell->vertex(v)) > 0)
                  cell->set_refine_flag();
            t.execute_coarsening_and_refinement();
          }
      };
    }

    /// Five classes of 1 to 5 mm, S = 0.26 d_min (Fan et al.), A = 0.042.
    static continuum::SegregationParameters five_classes()
    {
      continuum::SegregationParameters p;
      p.diameters = {1e-3, 2e-3, 3e-3, 4e-3, 5e-3};
      p.segregation_length = 0.26e-3;
      p.diffusion_coefficient = 0.042;
      p.minimum_diffusivity = 1e-8;
      p.time_step = 0.02;
      return p;
    }
  };

  /// The same share 1/N of every class everywhere.
  template <int dim>
  class UniformMixture : public Function<dim>
  {
  public:
    explicit UniformMixture(unsigned int n_classes)
        : share(1.0 / n_classes)
    {
    }
    double value(const Point<dim> &, unsigned int = 0) const override { return share; }

  private:
    double share;
  };

  /// A sheared layer 0 <= z <= 1 mm at rest (no flow), gammadot = 100/s, e
  /// along +z, three classes of 10, 20 and 30 um with the polydisperse
  /// closure and D = A gammadot dbar^2 (no D_min), from a uniform mixture, on
  /// a strip of square cells (5 um at the 200 cells along z by default);
  /// after steady_time (ten times
  /// depth^2 / D at dbar = 20 um and A = 0.5) every transient is gone and
  /// every class's flux vanishes: c_k w_k e = D grad(c_k), which depends on
  /// S and A only through S / A.
  struct SteadyLayer
  {
    static constexpr double depth = 1e-3, shear_rate = 100;
    static inline const std::vector<double> diameters{10e-6, 20e-6, 30e-6};
    double steady_time = 10 * depth * depth / (0.5 * shear_rate * 20e-6 * 20e-6);
    double time_step = steady_time / 50;
    unsigned int cells = 200; ///< along z; the strip is four cells wide

    std::unique_ptr<continuum::SegregationProblem<2>> make(double S, double A,
                                                           bool discontinuity_capturing) const
    {
      continuum::SegregationParameters p;
      p.diameters = diameters;
      p.closure = continuum::SegregationClosure::polydisperse;
      p.segregation_length = S;
      p.diffusion_coefficient = A;
      p.minimum_diffusivity = 0;
      p.discontinuity_capturing = discontinuity_capturing;
      p.nonlinear_tolerance = 1e-12;
      p.time_step = time_step;
      const unsigned int n = cells;
      auto problem =
          std::make_unique<continuum::SegregationProblem<2>>(p, [n](Triangulation<2> &t) {
            GridGenerator::subdivided_hyper_rectangle(t, {4, n}, Point<2>(0, 0),
                                                      Point<2>(4 * depth / n, depth));
          });
      continuum::Kinematics<2> kinematics;
      kinematics.stream_function = &no_flow;
      kinematics.shear_rate = &uniform_shear;
      kinematics.surface_normal = Tensor<1, 2>({0.0, 1.0});
      problem->set_kinematics(kinematics);
      problem->set_initial_concentrations(uniform);
      return problem;
    }

    const Functions::ZeroFunction<2> no_flow;
    const Functions::ConstantFunction<2> uniform_shear{shear_rate};
    const UniformMixture<2> uniform{3};
  };
} // namespace segregation_test
