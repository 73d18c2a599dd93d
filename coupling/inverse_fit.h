#pragma once

#include <continuum/segregation_problem.h>

#include <deal.II/base/function.h>

#include <functional>
#include <memory>
#include <string>
#include <vector>

namespace coupling
{
  /// What the inverse fit compares: the continuum, made afresh for each
  /// (S, A) and started from the same initial condition, against target
  /// concentrations (one Function of the cross-section with a component per
  /// class) at given times.
  struct InverseFitProblem
  {
    std::function<std::unique_ptr<continuum::SegregationProblem<2>>(double S, double A)> make;
    std::vector<double> times;                        ///< [s] from the start
    std::vector<const dealii::Function<2> *> targets; ///< the concentrations at those times
    double area = 1;                                  ///< of the bed, for the rms [m^2]
    /// If set, the residuals are not the fields' but what the observer it
    /// makes of each continuum (at its start) returns at the i-th time;
    /// the targets are then unused.
    std::function<std::function<std::vector<double>(std::size_t i)>(
        const continuum::SegregationProblem<2> &)>
        observer;
  };

  struct InverseFit
  {
    double segregation_length = 0;    ///< S [m]
    double diffusion_coefficient = 0; ///< A
    double misfit_at_start = 0;       ///< rms of c_k - c_k^target over space, classes, times
    double misfit = 0;                ///< the same at the fit
    unsigned int solves = 0;          ///< continuum runs the fit took
    /// of those, runs whose Newton iterations failed: trial steps rejected
    unsigned int failed_solves = 0;
    std::string status; ///< Eigen's LevenbergMarquardt's
  };

  /// S and A that minimise the rms misfit, by Eigen's Levenberg-Marquardt
  /// (MINPACK's) on S/s0 and A/a0 with forward differences of 1 % (the
  /// solver's tolerances are far below the misfit's change over that),
  /// starting from @p s0 and @p a0. It stops at the first step after
  /// @p maximum_runs continuum runs of Eigen's (each step takes four: three
  /// for the Jacobian's forward differences, one for the trial). A trial
  /// whose continuum run fails to converge is rejected and a shorter step
  /// tried; the start's run must converge (its ConvergenceFailure goes to
  /// the caller).
  InverseFit fit_inversely(const InverseFitProblem &problem, double s0, double a0,
                           unsigned int maximum_runs = 40);

  /// The rms misfit of the continuum with @p S and @p A; @p residuals, if
  /// given, gets ||c_k - c_k^target||_L2 / sqrt(area) per time and class, or
  /// the observer's residuals per time.
  double misfit_of(const InverseFitProblem &problem, double S, double A,
                   std::vector<double> *residuals = nullptr);
} // namespace coupling
