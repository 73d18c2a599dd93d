#pragma once

#include <continuum/segregation_problem.h>

#include <deal.II/base/function.h>

#include <cmath>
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
    /// If set, called after every continuum run the fit makes, converged or
    /// not (its progress).
    std::function<void()> after_each_run;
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

    /// 95 % intervals from the misfit's curvature at the fit (below); NaN
    /// where the curvature does not fix them.
    double segregation_length_low = NAN, segregation_length_high = NAN;
    double diffusion_coefficient_low = NAN, diffusion_coefficient_high = NAN;
    /// Of ln S and ln A in those intervals' covariance: near +-1, S and A
    /// trade off along a valley of the misfit and are not separately fixed.
    double correlation = NAN;
    /// d ln A / d ln S along the valley (the curvature's softest direction).
    double valley_slope = NAN;
    bool identifiable = false; ///< |correlation| < 0.99
    std::string interval_note;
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
  ///
  /// The intervals: with u = (ln S, ln A) and F(u) the sum of the m squared
  /// residuals, the curvature H of F at the fit from eight more continuum
  /// runs (second differences with steps of 5 %), and the covariance of
  /// nonlinear least squares, C = 2 s^2 H^-1 with s^2 = F / (m - 2); each
  /// interval exp(u_i +- t_{0.975, m-2} sqrt(C_ii)). It treats the residuals
  /// as independent errors of one size, which the fields' (norms over the
  /// bed, correlated in time) only approximate.
  InverseFit fit_inversely(const InverseFitProblem &problem, double s0, double a0,
                           unsigned int maximum_runs = 40);

  /// The most continuum runs fit_inversely() makes with @p maximum_runs:
  /// Eigen's up to three past it, the first and last, the intervals' eight.
  constexpr unsigned int most_continuum_runs(unsigned int maximum_runs)
  {
    return maximum_runs + 3 + 2 + 8;
  }

  /// The rms misfit of the continuum with @p S and @p A; @p residuals, if
  /// given, gets ||c_k - c_k^target||_L2 / sqrt(area) per time and class, or
  /// the observer's residuals per time.
  double misfit_of(const InverseFitProblem &problem, double S, double A,
                   std::vector<double> *residuals = nullptr);
} // namespace coupling
