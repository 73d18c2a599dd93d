// The coarse-graining kernels of docs/coarse_graining.md: each integrates to
// one over its support in 1, 2 and 3 dimensions (grid quadrature), the Lucy
// polynomial vanishes smoothly at its cutoff, and the line integral along a
// branch vector integrates to one too and reduces to the kernel for a branch
// of zero length.

#include <coupling/coarse_graining_kernel.h>

#include <gtest/gtest.h>

#include <cmath>
#include <random>

namespace
{
  constexpr double width = 1e-5;

  /// The midpoint rule over the kernel's bounding box, cells of width h.
  template <int dim, typename Function>
  double grid_integral(double reach, double h, Function &&f)
  {
    const int n = static_cast<int>(std::ceil(2 * reach / h));
    double sum = 0;
    Eigen::Matrix<int, dim, 1> index = Eigen::Matrix<int, dim, 1>::Zero();
    while (true)
      {
        Eigen::Matrix<double, dim, 1> x;
        for (int a = 0; a < dim; ++a)
          x[a] = -reach + (index[a] + 0.5) * h;
        sum += f(x) * std::pow(h, dim);
        int a = 0;
        while (a < dim && ++index[a] == n)
          index[a++] = 0;
        if (a == dim)
          return sum;
      }
  }

  template <int dim>
  void expect_unit_integral(coupling::KernelType type, double h, double tolerance)
  {
    const coupling::Kernel<dim> kernel(type, width);
    const double integral =
        grid_integral<dim>(kernel.cutoff() + h, h, [&](const auto &x) { return kernel(x.norm()); });
    EXPECT_NEAR(integral, 1.0, tolerance) << dim << "-D, spacing w/" << width / h;
  }
} // namespace

TEST(CoarseGrainingKernel, LucyIntegratesToOneInOneTwoAndThreeDimensions)
{
  // Smooth at its cutoff: the midpoint rule converges at second order,
  // 1e-6 at a spacing of w/40 in 1-D and 2-D, 1e-5 at w/16 in 3-D (cost).
  expect_unit_integral<1>(coupling::KernelType::lucy, width / 40, 1e-6);
  expect_unit_integral<2>(coupling::KernelType::lucy, width / 40, 1e-6);
  expect_unit_integral<3>(coupling::KernelType::lucy, width / 16, 1e-5);
}

TEST(CoarseGrainingKernel, TruncatedGaussianIntegratesToOneWithinItsCutoffJump)
{
  // Normalised on its support, so exactly one in the limit; the jump of
  // exp(-4.5) phi(0) at the cutoff leaves a first-order quadrature error
  // of at most that jump over the cells the cutoff cuts: below h/w * 1 %.
  for (const double h : {width / 10, width / 40})
    {
      expect_unit_integral<1>(coupling::KernelType::gaussian, h, 0.02 * h / width);
      expect_unit_integral<2>(coupling::KernelType::gaussian, h, 0.02 * h / width);
    }
  expect_unit_integral<3>(coupling::KernelType::gaussian, width / 8, 0.02 / 8);
}

TEST(CoarseGrainingKernel, ValuesAtTheCentreAndTheCutoff)
{
  const coupling::Kernel<3> lucy(coupling::KernelType::lucy, width);
  const double c = 2 * width;
  EXPECT_NEAR(lucy(0), 105 / (16 * M_PI * c * c * c), 1e-12 * lucy(0));
  EXPECT_NEAR(lucy(c * (1 - 1e-4)), 0, 1e-10 * lucy(0)); // (1-u)^3 and its slope vanish
  EXPECT_EQ(lucy(c), 0);
  const coupling::Kernel<2> gaussian(coupling::KernelType::gaussian, width);
  EXPECT_NEAR(gaussian(3 * width * (1 - 1e-12)) / gaussian(0), std::exp(-4.5), 1e-9);
  EXPECT_EQ(gaussian(3 * width), 0);
  EXPECT_THROW(coupling::Kernel<2>(coupling::KernelType::lucy, 0), std::invalid_argument);
}

TEST(CoarseGrainingKernel, LineIntegralSpreadsOverTheBranchAndIntegratesToOne)
{
  using Point = Eigen::Vector2d;
  const coupling::Kernel<2> kernel(coupling::KernelType::lucy, width);
  const Point xi(0.3 * width, -0.2 * width);
  // A zero branch is the kernel itself; a branch is symmetric in its ends.
  const Point x(0.7 * width, 0.4 * width);
  EXPECT_NEAR(kernel.line_integral(x, xi, Point::Zero()), kernel((x - xi).norm()),
              1e-12 * kernel(0));
  const Point branch(-1.5 * width, 0.8 * width);
  EXPECT_NEAR(kernel.line_integral(x, xi, branch), kernel.line_integral(x, xi - branch, -branch),
              1e-12 * kernel(0));
  // Over space, psi integrates to one for any branch (each point of the
  // line carries a unit kernel), to the grid's accuracy.
  const double reach = kernel.cutoff() + branch.norm() + width;
  const double integral = grid_integral<2>(
      reach, width / 20, [&](const Point &y) { return kernel.line_integral(y, xi, branch); });
  EXPECT_NEAR(integral, 1.0, 1e-5);
}

// The quadrature along the branch against a midpoint sum of 20,000 points,
// for branches of 0.3 to 3 w in every direction and nodes all around them
// (every tenth on the branch, where the kernel's |x|^3 cusp sits): within
// 2e-5 of the kernel's peak there (1e-5 measured), 3e-6 elsewhere (2.6e-6).
TEST(CoarseGrainingKernel, LineIntegralQuadratureIsAccurate)
{
  using Point = Eigen::Vector2d;
  const coupling::Kernel<2> kernel(coupling::KernelType::lucy, width);
  std::mt19937_64 random(5);
  std::uniform_real_distribution<double> unit(-1, 1);
  double worst = 0, worst_off = 0;
  for (int trial = 0; trial < 300; ++trial)
    {
      const Point from = width * Point(unit(random), unit(random));
      const double angle = M_PI * unit(random);
      const double length = width * (1.65 + 1.35 * unit(random));
      const Point branch = length * Point(std::cos(angle), std::sin(angle));
      const Point x = trial % 10 == 0 ? Point(from - 0.37 * branch)
                                      : Point(3 * width * Point(unit(random), unit(random)));
      constexpr int n = 20000;
      double reference = 0;
      for (int q = 0; q < n; ++q)
        reference += kernel((x - from + (q + 0.5) / n * branch).norm()) / n;
      const double error = std::abs(kernel.line_integral(x, from, branch) - reference);
      (trial % 10 == 0 ? worst : worst_off) = std::max(trial % 10 == 0 ? worst : worst_off, error);
    }
  EXPECT_LT(worst, 2e-5 * kernel(0));
  EXPECT_LT(worst_off, 3e-6 * kernel(0));
}
