// The inverse fit recovers the S0 and A0 of concentrations the continuum
// itself made, with 5 % noise on every nodal value (docs/fit.md).

#include "segregation_test_cases.h"

#include <coupling/inverse_fit.h>

#include <deal.II/numerics/fe_field_function.h>

#include <gtest/gtest.h>

#include <iostream>
#include <random>

namespace
{
  using namespace dealii;
  using namespace segregation_test;

  /// The test drum's continuum from a uniform mixture, made afresh for each
  /// (S, A), and its S0 = 0.26 mm and A0 = 0.2. D must show on this mesh:
  /// with A = 0.2 the fronts of segregation are a few cells wide, and without
  /// the residual viscosity no numerical diffusion hides D (on 64 cells the
  /// viscosity is 100 times D at A = 0.042).
  struct FitDrum
  {
    FitDrum()
    {
      p.time_step = period / 20;
      p.nonlinear_tolerance = 1e-6;
      p.diffusion_coefficient = 0.2;
      p.discontinuity_capturing = false;
    }

    std::unique_ptr<continuum::SegregationProblem<2>> make(double S, double A) const
    {
      continuum::SegregationParameters q = p;
      q.segregation_length = S;
      q.diffusion_coefficient = A;
      auto problem = std::make_unique<continuum::SegregationProblem<2>>(q, drum.mesh(2));
      problem->set_kinematics(drum.kinematics());
      problem->set_initial_concentrations(uniform);
      return problem;
    }

    /// What quarter_rotation_targets() makes, kept alive for the fit.
    struct Targets
    {
      std::unique_ptr<continuum::SegregationProblem<2>> truth;
      std::vector<Vector<double>> nodal;
      std::vector<std::unique_ptr<Functions::FEFieldFunction<2>>> functions;
    };

    /// The "DEM": the continuum with S0 and A0 at a quarter, half, three
    /// quarters and one rotation, each nodal value times 1 + @p noise N(0, 1),
    /// as @p fit_problem's times and targets.
    Targets quarter_rotation_targets(coupling::InverseFitProblem &fit_problem, double noise) const
    {
      Targets made{make(p.segregation_length, p.diffusion_coefficient), {}, {}};
      for (int quarter = 1; quarter <= 4; ++quarter)
        {
          fit_problem.times.push_back(quarter * period / 4);
          made.truth->run(fit_problem.times.back(), INFINITY, {});
          made.nodal.emplace_back(made.truth->concentrations());
        }
      std::mt19937_64 random(5);
      std::normal_distribution<double> normal(0, noise);
      for (Vector<double> &values : made.nodal)
        {
          if (noise > 0)
            for (double &value : values)
              value *= 1 + normal(random);
          made.functions.push_back(std::make_unique<Functions::FEFieldFunction<2>>(
              made.truth->dofs(), values, made.truth->mapping_of_the_bed()));
          fit_problem.targets.push_back(made.functions.back().get());
        }
      return made;
    }

    const DrumBed drum;
    const double period = 2 * M_PI / DrumBed::omega;
    continuum::SegregationParameters p = DrumBed::five_classes();
    const UniformMixture<2> uniform{5};
  };

  TEST(InverseFit, RecoversSAndAOfTheContinuumsOwnConcentrationsThroughFivePercentNoise)
  {
    const FitDrum fit_drum;
    const double s0 = fit_drum.p.segregation_length, a0 = fit_drum.p.diffusion_coefficient;
    coupling::InverseFitProblem fit_problem;
    fit_problem.make = [&](double S, double A) { return fit_drum.make(S, A); };
    fit_problem.area = fit_drum.drum.bed.area();
    const auto targets = fit_drum.quarter_rotation_targets(fit_problem, 0.05);

    const coupling::InverseFit fit = coupling::fit_inversely(fit_problem, 1.5 * s0, 0.6 * a0);
    std::cout << "from S = 1.5 S0, A = 0.6 A0: S / S0 = " << fit.segregation_length / s0
              << ", A / A0 = " << fit.diffusion_coefficient / a0 << " after " << fit.solves
              << " continuum runs (" << fit.status << "); rms misfit " << fit.misfit_at_start
              << " -> " << fit.misfit << ", at S0 and A0 "
              << coupling::misfit_of(fit_problem, s0, a0) << "; 95 % S / S0 "
              << fit.segregation_length_low / s0 << " to " << fit.segregation_length_high / s0
              << ", A / A0 " << fit.diffusion_coefficient_low / a0 << " to "
              << fit.diffusion_coefficient_high / a0 << ", correlation " << fit.correlation
              << ", valley d ln A / d ln S = " << fit.valley_slope << '\n';
    EXPECT_NEAR(fit.segregation_length / s0, 1, 0.10);
    EXPECT_NEAR(fit.diffusion_coefficient / a0, 1, 0.10);
    EXPECT_LT(fit.misfit, fit.misfit_at_start);
    EXPECT_EQ(fit.status.rfind("converged", 0), 0u) << fit.status;
    // The 95 % intervals hold S0 and A0.
    EXPECT_LT(fit.segregation_length_low, s0);
    EXPECT_GT(fit.segregation_length_high, s0);
    EXPECT_LT(fit.diffusion_coefficient_low, a0);
    EXPECT_GT(fit.diffusion_coefficient_high, a0);
  }

  // The same through an observer (Inverse fit target = shares): the
  // residuals are scalar observables of the continuum, here the centroids of
  // the smallest and the largest class at every eighth of two rotations, each
  // target with 5 % noise on its displacement from the bed's centroid.
  TEST(InverseFit, RecoversSAndAThroughObservablesWithFivePercentNoise)
  {
    const FitDrum fit_drum;
    const double period = fit_drum.period;
    const double s0 = fit_drum.p.segregation_length, a0 = fit_drum.p.diffusion_coefficient;
    auto make = [&](double S, double A) { return fit_drum.make(S, A); };
    // x and z of the centroids of classes 0 and 4, less the bed's.
    auto observables = [](const continuum::SegregationProblem<2> &c) {
      const auto one = c.integrate([](const Point<2> &) { return 1.0; });
      const auto x = c.integrate([](const Point<2> &q) { return q[0]; });
      const auto z = c.integrate([](const Point<2> &q) { return q[1]; });
      double total = 0, bed_x = 0, bed_z = 0;
      for (std::size_t k = 0; k < one.size(); ++k)
        {
          total += one[k];
          bed_x += x[k];
          bed_z += z[k];
        }
      std::vector<double> o;
      for (const std::size_t k : {std::size_t(0), one.size() - 1})
        {
          o.push_back(x[k] / one[k] - bed_x / total);
          o.push_back(z[k] / one[k] - bed_z / total);
        }
      return o;
    };

    coupling::InverseFitProblem fit_problem;
    fit_problem.make = make;
    const auto truth = make(s0, a0);
    std::mt19937_64 random(5);
    std::normal_distribution<double> noise(0, 0.05);
    std::vector<std::vector<double>> targets;
    for (int eighth = 1; eighth <= 16; ++eighth)
      {
        fit_problem.times.push_back(eighth * period / 8);
        truth->run(fit_problem.times.back(), INFINITY, {});
        targets.push_back(observables(*truth));
        for (double &value : targets.back())
          value *= 1 + noise(random);
      }
    // Residuals relative to the largest displacement, as the shares' are
    // relative to the DEM's gain and index.
    double scale = 0;
    for (const auto &t : targets)
      for (const double value : t)
        scale = std::max(scale, std::abs(value));
    fit_problem.observer = [&](const continuum::SegregationProblem<2> &c) {
      return [&c, &targets, &observables, scale](std::size_t i) {
        std::vector<double> r = observables(c);
        for (std::size_t j = 0; j < r.size(); ++j)
          r[j] = (r[j] - targets[i][j]) / scale;
        return r;
      };
    };

    const coupling::InverseFit fit = coupling::fit_inversely(fit_problem, 1.5 * s0, 0.6 * a0);
    std::cout << "observables, from S = 1.5 S0, A = 0.6 A0: S / S0 = "
              << fit.segregation_length / s0 << ", A / A0 = " << fit.diffusion_coefficient / a0
              << " after " << fit.solves << " continuum runs (" << fit.status << "); misfit "
              << fit.misfit_at_start << " -> " << fit.misfit << "; 95 % S / S0 "
              << fit.segregation_length_low / s0 << " to " << fit.segregation_length_high / s0
              << ", A / A0 " << fit.diffusion_coefficient_low / a0 << " to "
              << fit.diffusion_coefficient_high / a0 << ", correlation " << fit.correlation << '\n';
    EXPECT_NEAR(fit.segregation_length / s0, 1, 0.10);
    EXPECT_NEAR(fit.diffusion_coefficient / a0, 1, 0.10);
    EXPECT_LT(fit.misfit, fit.misfit_at_start);
  }

  // A continuum run that fails to converge rejects the trial step instead of
  // ending the fit: here every run within 0.08 of (0.78 S0, 1.18 A0) fails,
  // where the fit's first step from 0.5 S0 and 1.6 A0 lands (measured
  // without it), as the Newton iterations would after a step too far. The
  // fit goes on and finds S0 within 10 % (the noise-free target of the fit
  // above) at a tenth of the start's misfit. (It ends at its 40 runs in the
  // valley of the misfit along which S and A trade off, A 12 % low, where
  // without the failure it reaches both within 0.1 % in 38 runs: after the
  // rejected step its steps along the valley are short.)
  TEST(InverseFit, RejectsTrialStepsWhoseContinuumRunFails)
  {
    const FitDrum fit_drum;
    const double s0 = fit_drum.p.segregation_length, a0 = fit_drum.p.diffusion_coefficient;
    coupling::InverseFitProblem fit_problem;
    fit_problem.make = [&](double S, double A) {
      if (std::abs(S / s0 - 0.78) < 0.08 && std::abs(A / a0 - 1.18) < 0.08)
        throw continuum::ConvergenceFailure("the test's failing region");
      return fit_drum.make(S, A);
    };
    fit_problem.area = fit_drum.drum.bed.area();
    const auto targets = fit_drum.quarter_rotation_targets(fit_problem, 0);
    const coupling::InverseFit fit = coupling::fit_inversely(fit_problem, 0.5 * s0, 1.6 * a0);
    std::cout << "runs in a region fail: S / S0 = " << fit.segregation_length / s0
              << ", A / A0 = " << fit.diffusion_coefficient / a0 << " after " << fit.solves
              << " runs, " << fit.failed_solves << " failed (" << fit.status << "); misfit "
              << fit.misfit_at_start << " -> " << fit.misfit << "\n";
    EXPECT_NEAR(fit.segregation_length / s0, 1, 0.10);
    EXPECT_GT(fit.failed_solves, 0u);
    EXPECT_LT(fit.misfit, 0.1 * fit.misfit_at_start);
  }

  // Where only a combination of S and A shows, the fit says so: the steady
  // layer's concentrations depend on S / A alone (SteadyLayer), so the misfit
  // against them (1 % noise on every nodal value) has a valley along
  // ln A = ln S + const, whose slope d ln A / d ln S is 1; the fit finds the
  // ratio S0 / A0 (within 2 %), and calls S and A not separately fixed.
  TEST(InverseFit, SaysWhenOnlyTheRatioOfSAndAIsFixed)
  {
    // Coarser and longer steps than the diffusion tests need: 50 cells, 20 steps.
    SteadyLayer layer;
    layer.cells = 50;
    layer.time_step = layer.steady_time / 20;
    const double s0 = 1.8e-6, a0 = 0.5;
    coupling::InverseFitProblem fit_problem;
    fit_problem.make = [&](double S, double A) { return layer.make(S, A, false); };
    fit_problem.area = 4 * SteadyLayer::depth / layer.cells * SteadyLayer::depth;
    fit_problem.times = {layer.steady_time};
    auto truth = layer.make(s0, a0, false);
    truth->run(layer.steady_time, INFINITY, {});
    Vector<double> values(truth->concentrations());
    std::mt19937_64 random(3);
    std::normal_distribution<double> noise(0, 0.01);
    for (double &value : values)
      value *= 1 + noise(random);
    const Functions::FEFieldFunction<2> target(truth->dofs(), values, truth->mapping_of_the_bed());
    fit_problem.targets.push_back(&target);
    const coupling::InverseFit fit = coupling::fit_inversely(fit_problem, 1.5 * s0, 0.6 * a0);
    const double ratio = fit.segregation_length / fit.diffusion_coefficient / (s0 / a0);
    std::cout << "steady layer: S / S0 = " << fit.segregation_length / s0
              << ", A / A0 = " << fit.diffusion_coefficient / a0
              << ", (S / A) / (S0 / A0) = " << ratio << "; correlation " << fit.correlation
              << ", valley d ln A / d ln S = " << fit.valley_slope << ", identifiable "
              << fit.identifiable << " (" << fit.interval_note << ")\n";
    EXPECT_NEAR(ratio, 1, 0.02);
    EXPECT_NEAR(fit.valley_slope, 1, 0.05);
    EXPECT_FALSE(fit.identifiable);
  }

  // Continuum/Inverse fit maximum runs: from 3 S0 and 0.3 A0 the fit stops
  // at the end of the step in which it passes that many runs, and says so.
  TEST(InverseFit, StopsAtItsStepAfterTheMaximumNumberOfContinuumRuns)
  {
    const FitDrum fit_drum;
    const double s0 = fit_drum.p.segregation_length, a0 = fit_drum.p.diffusion_coefficient;
    coupling::InverseFitProblem fit_problem;
    fit_problem.make = [&](double S, double A) { return fit_drum.make(S, A); };
    fit_problem.area = fit_drum.drum.bed.area();
    const auto truth = fit_problem.make(s0, a0);
    fit_problem.times.push_back(fit_drum.period / 2);
    truth->run(fit_problem.times.back(), INFINITY, {});
    const Vector<double> values(truth->concentrations());
    const Functions::FEFieldFunction<2> target(truth->dofs(), values, truth->mapping_of_the_bed());
    fit_problem.targets.push_back(&target);

    const unsigned int maximum_runs = 4;
    const coupling::InverseFit fit =
        coupling::fit_inversely(fit_problem, 3 * s0, 0.3 * a0, maximum_runs);
    std::cout << "at most " << maximum_runs << " runs: " << fit.solves << " in all (" << fit.status
              << "), S / S0 = " << fit.segregation_length / s0 << '\n';
    EXPECT_EQ(fit.status, "stopped: too many continuum runs");
    // Eigen's runs, from the maximum to three past it (a step takes four),
    // plus the fit's first and last and the intervals' eight.
    EXPECT_GE(fit.solves, maximum_runs + 10);
    EXPECT_LE(fit.solves, maximum_runs + 13);
    EXPECT_THROW(coupling::fit_inversely(fit_problem, s0, a0, 0), std::invalid_argument);
  }
} // namespace
