// The analytic flowing-layer kinematics: divergence-free (by finite
// differences), no flux through the drum wall or the free surface, solid-body
// rotation below the layer, and the layer's shear rate and flux as the model
// gives them.

#include <continuum/flowing_layer.h>

#include <gtest/gtest.h>

#include <cmath>
#include <random>

namespace
{
  using dealii::Point;
  using dealii::Tensor;

  constexpr double radius = 1e-3, omega = 6.0, delta_0 = 1e-4;

  struct Drum
  {
    Tensor<1, 2> normal;
    double offset;
    continuum::FlowingLayer layer;

    Drum(double angle_deg, double d)
        : normal({std::sin(angle_deg * M_PI / 180), std::cos(angle_deg * M_PI / 180)})
        , offset(d)
        , layer(radius, normal, d, omega, delta_0)
    {
    }
  };

  // div u = d u_x / dx + d u_z / dz by central differences of step h, away
  // from the layer's base, where u jumps (a shear band of the model).
  TEST(FlowingLayer, VelocityIsDivergenceFree)
  {
    const Drum drum(30, -0.4 * radius);
    const Tensor<1, 2> tangent({drum.normal[1], -drum.normal[0]});
    std::mt19937_64 random(1);
    std::uniform_real_distribution<double> unit(-1, 1);
    const double h = 1e-4 * delta_0;
    int checked = 0;
    for (int trial = 0; trial < 4000 && checked < 400; ++trial)
      {
        const Point<2> p(radius * unit(random), radius * unit(random));
        const double x = p * tangent, s = p * drum.normal - drum.offset;
        const double delta = drum.layer.thickness(x);
        if (p.norm() > 0.99 * radius || s > -h * 10 || std::abs(s + delta) < 10 * h)
          continue;
        auto u = [&](double dx, double dz) { return drum.layer.velocity(p + Point<2>(dx, dz)); };
        const double divergence = (u(h, 0)[0] - u(-h, 0)[0] + u(0, h)[1] - u(0, -h)[1]) / (2 * h);
        EXPECT_LT(std::abs(divergence), 1e-5 * omega) << "at " << p;
        ++checked;
      }
    EXPECT_EQ(checked, 400);
  }

  // The stream function vanishes on the whole boundary, so the velocity is
  // tangential to the drum wall and to the surface; below the layer the bed
  // turns with the drum.
  TEST(FlowingLayer, NothingCrossesTheBedsBoundary)
  {
    const Drum drum(30, -0.4 * radius);
    const Tensor<1, 2> tangent({drum.normal[1], -drum.normal[0]});
    const double length = std::sqrt(radius * radius - drum.offset * drum.offset);
    for (int k = 1; k < 100; ++k)
      {
        const double x = length * (-1 + 2.0 * k / 100);
        const Point<2> on_surface(drum.offset * drum.normal + x * tangent);
        EXPECT_NEAR(drum.layer.velocity(on_surface) * drum.normal, 0, 1e-12 * omega * radius);
        EXPECT_NEAR(drum.layer.stream_function(on_surface), 0, 1e-15 * omega * radius * radius);
      }
    for (int k = 0; k < 360; ++k)
      {
        const double angle = 2 * M_PI * k / 360;
        const Point<2> on_wall(radius * std::cos(angle), radius * std::sin(angle));
        if (on_wall * drum.normal > drum.offset - 1e-9 * radius)
          continue;
        const Tensor<1, 2> outward = on_wall / radius;
        EXPECT_NEAR(drum.layer.velocity(on_wall) * outward, 0, 1e-9 * omega * radius) << angle;
        EXPECT_NEAR(drum.layer.stream_function(on_wall), 0, 1e-15 * omega * radius * radius);
      }
    // Deep in the bed: omega x p, about +y, as the DEM's drum turns.
    const Point<2> deep(0.1 * radius, -0.9 * radius);
    const Tensor<1, 2> u = drum.layer.velocity(deep);
    EXPECT_NEAR(u[0], omega * deep[1], 1e-12 * omega * radius);
    EXPECT_NEAR(u[1], -omega * deep[0], 1e-12 * omega * radius);
    EXPECT_EQ(drum.layer.shear_rate(deep), 0.0);
  }

  // At the middle of the surface the layer is delta_0 thick, the velocity
  // along the surface falls linearly from 2 u_bar to zero across it, and its
  // flux u_bar delta_0 is what the bed below brings up, Omega (L^2 - x^2)/2
  // but for the layer's own depth: Omega (R^2 - (d - delta_0)^2) / 2.
  TEST(FlowingLayer, LayerHasTheModelsProfileAndShearRate)
  {
    const Drum drum(30, -0.4 * radius);
    const double d = drum.offset;
    const double flux = 0.5 * omega * (radius * radius - (d - delta_0) * (d - delta_0));
    EXPECT_NEAR(drum.layer.thickness(0), delta_0, 1e-15);
    double integral = 0;
    const int n = 1000;
    for (int k = 0; k < n; ++k)
      {
        const double s = -delta_0 * (k + 0.5) / n;
        const Point<2> p((d + s) * drum.normal);
        const Tensor<1, 2> tangent({drum.normal[1], -drum.normal[0]});
        const double along = drum.layer.velocity(p) * tangent;
        EXPECT_NEAR(along, 2 * flux / delta_0 * (1 + s / delta_0), 1e-9 * omega * radius);
        integral += along * delta_0 / n;
      }
    EXPECT_NEAR(integral / flux, 1.0, 1e-9);
    const Point<2> middle((d - 0.5 * delta_0) * drum.normal);
    const double length_squared = radius * radius - d * d;
    EXPECT_NEAR(drum.layer.shear_rate(middle) / drum.layer.nominal_shear_rate(),
                1 + (2 * d * delta_0 - delta_0 * delta_0) / length_squared, 1e-12);
  }
} // namespace
