// The advection-segregation-diffusion solver: convergence orders in space
// (manufactured solutions, 2-D and 3-D, degree 1 and 2) and in time (CN and
// BDF2), conservation of every class and of sum c_k = 1 in a drum's bed, the
// steady logistic balance of segregation and diffusion, and SUPG against
// plain Galerkin at a cell Peclet number of 100 and in a transient drum run.

#include "segregation_test_cases.h"

#include <base/input_error.h>

#include <deal.II/lac/petsc_vector.h>

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <iostream>

namespace
{
  using namespace segregation_test;
  using continuum::SegregationClosure;
  using continuum::SegregationParameters;
  using continuum::SegregationProblem;
  using continuum::Stabilisation;
  using continuum::TimeScheme;

  /// One class, D = 0.05, the manufactured source, stepped to the steady
  /// state by BDF2 with dt = 1e3 (every transient decays 1e3-fold per step):
  /// the L2 error at 2^r cells per side for each r in @p refinements.
  template <int dim>
  std::vector<double> manufactured_errors(unsigned int degree, Stabilisation stabilisation,
                                          const std::vector<unsigned int> &refinements,
                                          bool discontinuity_capturing = true)
  {
    constexpr double diffusivity = 0.05;
    SegregationParameters p;
    p.diameters = {1e-3};
    p.diffusion_coefficient = 0;
    p.minimum_diffusivity = diffusivity;
    p.degree = degree;
    p.stabilisation = stabilisation;
    p.discontinuity_capturing = discontinuity_capturing;
    p.time_step = 1e3;
    const ManufacturedStreamFunction<dim> psi;
    const Functions::ZeroFunction<dim> no_shear;
    ManufacturedSource<dim> source(diffusivity);
    const ManufacturedConcentration<dim> exact;
    std::vector<double> errors;
    for (const unsigned int r : refinements)
      {
        SegregationProblem<dim> problem(p, [r](Triangulation<dim> &t) {
          GridGenerator::hyper_cube(t);
          t.refine_global(r);
        });
        continuum::Kinematics<dim> kinematics;
        kinematics.stream_function = &psi;
        kinematics.shear_rate = &no_shear;
        kinematics.surface_normal[dim - 1] = 1;
        problem.set_kinematics(kinematics);
        problem.set_source(source);
        problem.set_initial_concentrations(exact);
        for (int step = 0; step < 4; ++step)
          problem.solve_time_step();
        errors.push_back(problem.l2_error(0, exact));
      }
    return errors;
  }

  template <int dim>
  void expect_spatial_order(unsigned int degree, Stabilisation stabilisation,
                            const std::vector<unsigned int> &refinements,
                            bool discontinuity_capturing = true)
  {
    const auto errors =
        manufactured_errors<dim>(degree, stabilisation, refinements, discontinuity_capturing);
    for (std::size_t i = 0; i + 1 < errors.size(); ++i)
      {
        const double order = std::log2(errors[i] / errors[i + 1]);
        std::cout << dim << "-D Q" << degree
                  << (stabilisation == Stabilisation::supg ? " SUPG" : " Galerkin")
                  << (discontinuity_capturing ? " with capturing" : "") << ": 2^"
                  << refinements[i + 1] << " cells per side, L2 error " << errors[i + 1]
                  << ", order " << order << "\n";
        EXPECT_NEAR(order, degree + 1.0, 0.2);
      }
  }

  TEST(SegregationProblem, ConvergesAtTheOptimalOrderInTwoDimensions)
  {
    for (const auto stabilisation : {Stabilisation::supg, Stabilisation::galerkin})
      {
        expect_spatial_order<2>(1, stabilisation, {3, 4, 5});
        expect_spatial_order<2>(2, stabilisation, {3, 4, 5});
      }
  }

  TEST(SegregationProblem, ConvergesAtTheOptimalOrderInThreeDimensions)
  {
    expect_spatial_order<3>(1, Stabilisation::supg, {3, 4, 5});
    // Q2 on 4^3 cells is not yet asymptotic with the capturing's viscosity
    // c_R h^2 |R| (order 3.5 from 4^3 to 8^3); without it, it is. From 8^3 to
    // 16^3 the order with it is optimal too, at a larger error.
    expect_spatial_order<3>(2, Stabilisation::supg, {2, 3, 4}, false);
    expect_spatial_order<3>(2, Stabilisation::supg, {3, 4}, true);
  }

  /// Five classes start mixed in the drum's bed and segregate for one
  /// rotation: each class's amount and sum c_k = 1 must hold as solved (no
  /// clipping, no renormalisation), and the bed must segregate radially,
  /// the small particles into a core below the middle of the surface, the
  /// large ones to the periphery. On the bed's mesh, and on one with the
  /// flowing layer refined once more (hanging nodes).
  void expect_conservation_in_the_drum(unsigned int layer_levels)
  {
    const DrumBed drum;
    SegregationParameters p = DrumBed::five_classes();
    SegregationProblem<2> problem(p, drum.mesh(3, layer_levels));
    problem.set_kinematics(drum.kinematics());
    problem.set_initial_concentrations(UniformMixture<2>(5));
    const auto one = [](const Point<2> &) { return 1.0; };
    const Point<2> middle_of_surface = drum.bed.offset * drum.bed.normal;
    const auto distance = [&](const Point<2> &x) { return x.distance(middle_of_surface); };
    const auto initial = problem.integrate(one);

    double worst_sum = 0, lowest = 1;
    while (problem.time() < 2 * M_PI / DrumBed::omega)
      {
        problem.solve_time_step();
        worst_sum = std::max(worst_sum, problem.sum_defect());
        lowest = std::min(lowest, problem.concentration_range().first);
      }
    const auto amounts = problem.integrate(one);
    const auto moments = problem.integrate(distance);
    double worst_amount = 0;
    for (unsigned int k = 0; k < 5; ++k)
      worst_amount = std::max(worst_amount, std::abs(amounts[k] / initial[k] - 1));
    const double outwards = moments[4] / amounts[4] - moments[0] / amounts[0];
    std::cout << problem.n_cells() << " cells, " << problem.n_nonlinear_iterations()
              << " Newton iterations, " << problem.n_linear_iterations()
              << " GMRES iterations; worst relative change of an amount " << worst_amount
              << ", of sum c_k " << worst_sum << ", lowest c_k " << lowest
              << "; the large class's mean distance from the middle of the surface exceeds "
                 "the small one's by "
              << outwards * 1e3 << " mm\n";
    EXPECT_LT(worst_amount, 1e-10);
    EXPECT_LT(worst_sum, 1e-10);
    EXPECT_GT(lowest, -1e-3);
    EXPECT_GT(outwards, 1e-3);
  }

  TEST(SegregationProblem, ConservesEveryClassAndTheirSumInTheDrum)
  {
    expect_conservation_in_the_drum(0);
    expect_conservation_in_the_drum(1);
  }

  /// The radial moments of each class, int |x - x_0| c_k / int c_k about
  /// the middle of the surface, after a quarter rotation from the mixture.
  std::vector<double> radial_moments_after_a_quarter_rotation(const SegregationParameters &p)
  {
    const DrumBed drum;
    SegregationProblem<2> problem(p, drum.mesh(2, 0));
    problem.set_kinematics(drum.kinematics());
    problem.set_initial_concentrations(UniformMixture<2>(5));
    while (problem.time() < 0.5 * M_PI / DrumBed::omega)
      problem.solve_time_step();
    const Point<2> middle_of_surface = drum.bed.offset * drum.bed.normal;
    const auto moments =
        problem.integrate([&](const Point<2> &x) { return x.distance(middle_of_surface); });
    const auto amounts = problem.integrate([](const Point<2> &) { return 1.0; });
    std::vector<double> mean(5);
    for (unsigned int k = 0; k < 5; ++k)
      mean[k] = moments[k] / amounts[k];
    return mean;
  }

  /// The per-class closure with the profile a ln d_k + b is the polydisperse
  /// one (the profile is rescaled to the span of ln d), to round-off; with
  /// the middle classes' profile lowered to the smallest's they segregate
  /// as the small class does.
  TEST(SegregationProblem, PerClassClosureOfTheLogarithmicProfileIsThePolydisperseOne)
  {
    SegregationParameters polydisperse = DrumBed::five_classes();
    polydisperse.nonlinear_tolerance = 1e-12;
    SegregationParameters per_class = polydisperse;
    per_class.closure = SegregationClosure::per_class;
    for (const double d : per_class.diameters)
      per_class.class_profile.push_back(3 * std::log(d) + 7);
    const auto expected = radial_moments_after_a_quarter_rotation(polydisperse);
    const auto same = radial_moments_after_a_quarter_rotation(per_class);
    for (unsigned int k = 0; k < 5; ++k)
      EXPECT_NEAR(same[k], expected[k], 1e-12 * expected[k]) << "class " << k;

    // Classes of one profile value move as one; the two above the mean of
    // ln d, which the polydisperse closure sends outwards, now go inwards.
    per_class.class_profile = {0, 0, 0, 0, 1};
    const auto lowered = radial_moments_after_a_quarter_rotation(per_class);
    for (unsigned int k = 1; k < 4; ++k)
      EXPECT_NEAR(lowered[k], lowered[0], 1e-12 * lowered[0]) << "class " << k;
    for (unsigned int k = 2; k < 4; ++k)
      EXPECT_LT(lowered[k], expected[k] - 0.1 * (expected[4] - expected[0])) << "class " << k;
    EXPECT_GT(lowered[4], lowered[0]);
  }

  TEST(SegregationProblem, PerClassClosureNeedsAProfileOfOneValuePerClass)
  {
    SegregationParameters p = DrumBed::five_classes();
    p.closure = SegregationClosure::per_class;
    p.class_profile = {0, 1, 2};
    EXPECT_THROW(p.validate(), base::InputError);
    p.class_profile = {1, 0, 0, 0, 1};
    EXPECT_THROW(p.validate(), base::InputError);
    p.class_profile = {0, 0, 0, 0, 1};
    EXPECT_NO_THROW(p.validate());
  }

  /// Two classes, no flow, gammadot = 1, D constant: the steady balance
  /// S c (1 - c) = D dc/dz of the bidisperse closure is the logistic profile
  /// c_l = 1 / (1 + exp(-(z - 1/2) S / D)) in 0 <= z <= 1.
  /// The relative L2 distance of the large class's steady profile to the
  /// logistic, e along +z given by the surface's normal or, with the normal
  /// along x, by a pressure falling with z (e = -grad p / |grad p|, g_0 = 0).
  double logistic_error(bool from_pressure)
  {
    SegregationParameters p;
    p.diameters = {1e-3, 2e-3};
    p.closure = SegregationClosure::bidisperse;
    p.segregation_length = 1;
    p.diffusion_coefficient = 0;
    p.minimum_diffusivity = 0.05;
    p.time_step = 0.5;
    SegregationProblem<2> problem(p, [](Triangulation<2> &t) {
      GridGenerator::subdivided_hyper_rectangle(t, {1, 200}, Point<2>(0, 0), Point<2>(0.005, 1));
    });
    const Functions::ZeroFunction<2> no_flow;
    const Functions::ConstantFunction<2> unit_shear(1.0);
    const ScalarFunctionFromFunctionObject<2> pressure(
        [](const Point<2> &x) { return 1e3 * (1 - x[1]); });
    continuum::Kinematics<2> kinematics;
    kinematics.stream_function = &no_flow;
    kinematics.shear_rate = &unit_shear;
    kinematics.surface_normal =
        Tensor<1, 2>({from_pressure ? 1.0 : 0.0, from_pressure ? 0.0 : 1.0});
    kinematics.pressure = from_pressure ? &pressure : nullptr;
    problem.set_kinematics(kinematics);
    problem.set_initial_concentrations(UniformMixture<2>(2));
    problem.run(100, 100, {});

    const double length = p.minimum_diffusivity / p.segregation_length;
    const ScalarFunctionFromFunctionObject<2> logistic(
        [length](const Point<2> &x) { return 1 / (1 + std::exp(-(x[1] - 0.5) / length)); });
    double norm_squared = 0; // of the logistic over the strip, by the midpoint rule
    for (int i = 0; i < 100000; ++i)
      norm_squared += std::pow(logistic.value(Point<2>(0, (i + 0.5) / 100000)), 2) * 0.005e-5;
    return problem.l2_error(1, logistic) / std::sqrt(norm_squared);
  }

  /// Two classes, no flow, gammadot = 1, D constant: the steady balance
  /// S c (1 - c) = D dc/dz of the bidisperse closure is the logistic profile
  /// c_l = 1 / (1 + exp(-(z - 1/2) S / D)) in 0 <= z <= 1.
  TEST(SegregationProblem, SteadyBidisperseProfileIsLogistic)
  {
    const double along_the_normal = logistic_error(false);
    const double down_the_pressure = logistic_error(true);
    std::cout << "logistic profile, S/D = 20, 200 cells: relative L2 error " << along_the_normal
              << " (e the normal), " << down_the_pressure << " (e down the pressure gradient)\n";
    EXPECT_LT(along_the_normal, 0.01);
    EXPECT_LT(down_the_pressure, 0.01);
  }

  /// Steady advection-diffusion along x at u = 1 with c = 0 at x = 0 and
  /// c = 1 at x = 1, on 20 cells with cell Peclet number u h / (2 D) = 100:
  /// the exact profile is a boundary layer far thinner than a cell.
  struct BoundaryLayer
  {
    std::pair<double, double> range; ///< the lowest and highest nodal value
    double largest_cell_peclet_number;
  };

  BoundaryLayer boundary_layer(Stabilisation stabilisation, bool discontinuity_capturing)
  {
    constexpr double h = 0.05, peclet = 100;
    SegregationParameters p;
    p.diameters = {1e-3};
    p.diffusion_coefficient = 0;
    p.minimum_diffusivity = h / (2 * peclet);
    p.stabilisation = stabilisation;
    p.discontinuity_capturing = discontinuity_capturing;
    p.time_step = 1e3;
    SegregationProblem<2> problem(p, [](Triangulation<2> &t) {
      GridGenerator::subdivided_hyper_rectangle(t, {20, 1}, Point<2>(0, 0), Point<2>(1, h),
                                                /*colorize=*/true);
    });
    const ScalarFunctionFromFunctionObject<2> psi([](const Point<2> &x) { return x[1]; });
    const Functions::ZeroFunction<2> no_shear;
    continuum::Kinematics<2> kinematics;
    kinematics.stream_function = &psi; // u = (d psi/dy, -d psi/dx) = (1, 0)
    kinematics.shear_rate = &no_shear;
    kinematics.surface_normal = Tensor<1, 2>({0.0, 1.0});
    problem.set_kinematics(kinematics);
    problem.fix_concentrations(0, {0.0});
    problem.fix_concentrations(1, {1.0});
    problem.set_initial_concentrations(Functions::ZeroFunction<2>());
    for (int step = 0; step < 4; ++step)
      problem.solve_time_step();
    return {problem.concentration_range(), problem.largest_cell_peclet_number()};
  }

  TEST(SegregationProblem, SupgStaysBoundedWhereGalerkinOscillates)
  {
    const BoundaryLayer supg_layer = boundary_layer(Stabilisation::supg, false);
    const auto supg = supg_layer.range;
    const auto galerkin = boundary_layer(Stabilisation::galerkin, false).range;
    const auto capturing = boundary_layer(Stabilisation::galerkin, true).range;
    // The solver reports the cell Peclet number the set-up was built for.
    EXPECT_NEAR(supg_layer.largest_cell_peclet_number, 100, 1e-9);
    std::cout << "cell Peclet number 100: SUPG in [" << supg.first << ", " << supg.second
              << "], Galerkin in [" << galerkin.first << ", " << galerkin.second
              << "], Galerkin with capturing in [" << capturing.first << ", " << capturing.second
              << "]\n";
    EXPECT_GE(supg.first, -1e-3);
    EXPECT_LE(supg.second, 1 + 1e-3);
    // The failure this test documents: Galerkin's nodal values swing far
    // outside [0, 1].
    EXPECT_LT(galerkin.first, -0.5);
  }

  /// Two classes with the bidisperse closure and D depending on c, in the
  /// manufactured rotating flow, from a smooth start to t = 0.4: the nodal
  /// max-norm distance to a run with dt / 16 at dt = 0.05, 0.025, 0.0125.
  /// The time schemes alone: the capturing's viscosity, lagged by a step, is
  /// first order in dt where it acts.
  std::vector<double> time_errors(TimeScheme scheme)
  {
    SegregationParameters p;
    p.diameters = {0.1, 0.2};
    p.closure = SegregationClosure::bidisperse;
    p.segregation_length = 0.2;
    p.diffusion_coefficient = 0.5;
    p.minimum_diffusivity = 1e-3;
    p.time_scheme = scheme;
    p.discontinuity_capturing = false;
    p.nonlinear_tolerance = 1e-13;
    const ManufacturedStreamFunction<2> psi;
    const Functions::ConstantFunction<2> unit_shear(1.0);
    const ScalarFunctionFromFunctionObject<2> large([](const Point<2> &x) {
      return 0.5 + 0.3 * std::cos(M_PI * x[0]) * std::cos(M_PI * x[1]);
    });
    const ScalarFunctionFromFunctionObject<2> small(
        [&large](const Point<2> &x) { return 1 - large.value(x); });
    const FunctionFromFunctionObjects<2> initial(
        {[&small](const Point<2> &x) { return small.value(x); },
         [&large](const Point<2> &x) { return large.value(x); }});
    auto solve = [&](double dt) {
      p.time_step = dt;
      auto problem = std::make_unique<SegregationProblem<2>>(p, [](Triangulation<2> &t) {
        GridGenerator::hyper_cube(t);
        t.refine_global(4);
      });
      continuum::Kinematics<2> kinematics;
      kinematics.stream_function = &psi;
      kinematics.shear_rate = &unit_shear;
      kinematics.surface_normal = Tensor<1, 2>({0.0, 1.0});
      problem->set_kinematics(kinematics);
      problem->set_initial_concentrations(initial);
      problem->run(0.4, 1, {});
      return problem;
    };
    const auto reference = solve(0.0125 / 16);
    std::vector<double> errors;
    for (const double dt : {0.05, 0.025, 0.0125})
      {
        const auto problem = solve(dt);
        PETScWrappers::MPI::Vector difference = problem->concentrations();
        difference -= reference->concentrations();
        errors.push_back(difference.linfty_norm());
      }
    return errors;
  }

  TEST(SegregationProblem, TimeSchemesConvergeAtSecondOrder)
  {
    for (const auto scheme : {TimeScheme::crank_nicolson, TimeScheme::bdf2})
      {
        const auto errors = time_errors(scheme);
        for (std::size_t i = 0; i + 1 < errors.size(); ++i)
          {
            const double order = std::log2(errors[i] / errors[i + 1]);
            std::cout << (scheme == TimeScheme::bdf2 ? "BDF2" : "Crank-Nicolson") << ": error "
                      << errors[i + 1] << ", order " << order << "\n";
            EXPECT_NEAR(order, 2.0, 0.2);
          }
      }
  }

  /// Two classes layered in the drum's bed, the interface a tanh profile two
  /// cells wide, carried for half a rotation through the flowing layer,
  /// where its shear thins the interface below the mesh's resolution: the
  /// largest overshoot above 1 or below 0 of a scheme.
  double transient_overshoot(Stabilisation stabilisation, bool discontinuity_capturing)
  {
    const DrumBed drum;
    SegregationParameters p = DrumBed::five_classes();
    p.diameters = {1e-3, 2e-3};
    p.stabilisation = stabilisation;
    p.discontinuity_capturing = discontinuity_capturing;
    SegregationProblem<2> problem(p, drum.mesh(4));
    problem.set_kinematics(drum.kinematics());
    const double depth = drum.bed.offset - 0.3 * DrumBed::radius, width = 0.006;
    const auto large = [&drum, depth, width](const Point<2> &x) {
      return 0.5 * (1 + std::tanh((x * drum.bed.normal - depth) / width));
    };
    problem.set_initial_concentrations(FunctionFromFunctionObjects<2>(
        {[&large](const Point<2> &x) { return 1 - large(x); }, large}));
    double overshoot = 0;
    while (problem.time() < M_PI / DrumBed::omega)
      {
        problem.solve_time_step();
        const auto range = problem.concentration_range();
        overshoot = std::max({overshoot, -range.first, range.second - 1});
      }
    return overshoot;
  }

  TEST(SegregationProblem, TransientOvershootOfEachScheme)
  {
    const double galerkin = transient_overshoot(Stabilisation::galerkin, false);
    const double supg = transient_overshoot(Stabilisation::supg, false);
    const double capturing = transient_overshoot(Stabilisation::supg, true);
    std::cout << "layered bed, half a rotation: overshoot Galerkin " << galerkin << ", SUPG "
              << supg << ", SUPG with discontinuity capturing " << capturing << "\n";
    EXPECT_LT(capturing, 0.01);
    // Without the capturing, SUPG alone overshoots by more than the 1 %
    // allowed; this is why the capturing is there (and on by default).
    EXPECT_GT(supg, 0.01);
  }
} // namespace
