#include <coupling/inverse_fit.h>
#include <coupling/kinematic_fit.h>

#include <Eigen/Core>
#include <Eigen/Eigenvalues>
#include <Eigen/LU>
#include <unsupported/Eigen/LevenbergMarquardt>
#include <unsupported/Eigen/NumericalDiff>

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace coupling
{
  double misfit_of(const InverseFitProblem &problem, double S, double A,
                   std::vector<double> *residuals)
  {
    // After the run, whether it converges or throws.
    struct AfterTheRun
    {
      const std::function<void()> &notify;
      ~AfterTheRun()
      {
        if (notify)
          notify();
      }
    } after_the_run{problem.after_each_run};
    const auto continuum = problem.make(S, A);
    const auto observe = problem.observer ? problem.observer(*continuum) : nullptr;
    double squares = 0;
    std::size_t count = 0;
    if (residuals)
      residuals->clear();
    auto add = [&](double r) {
      squares += r * r;
      ++count;
      if (residuals)
        residuals->push_back(r);
    };
    for (std::size_t s = 0; s < problem.times.size(); ++s)
      {
        continuum->run(problem.times[s], INFINITY, {});
        if (observe)
          for (const double r : observe(s))
            add(r);
        else
          for (unsigned int k = 0; k < problem.targets[s]->n_components; ++k)
            add(continuum->l2_error(k, *problem.targets[s]) / std::sqrt(problem.area));
      }
    return std::sqrt(squares / count);
  }

  namespace
  {
    /// The residuals as a function of x = (S/S0, A/A0), for Eigen: of order
    /// one, as its tolerance on the step relative to |x| needs (ln S/S0 is
    /// near zero at the optimum, which no step would satisfy). |x| keeps S
    /// and A positive.
    struct Residuals : Eigen::DenseFunctor<double>
    {
      Residuals(const InverseFitProblem &problem, double s0, double a0, int values, double penalty,
                unsigned int *solves, unsigned int *failures)
          : Eigen::DenseFunctor<double>(2, values)
          , problem(&problem)
          , s0(s0)
          , a0(a0)
          , penalty(penalty)
          , solves(solves)
          , failures(failures)
      {
      }

      /// A continuum run that does not converge (a trial step far out, where
      /// the fronts get too sharp for the mesh) gives every residual the
      /// penalty: its misfit is then above the start's, so Levenberg-Marquardt
      /// rejects the step and tries a shorter one.
      int operator()(const Eigen::VectorXd &x, Eigen::VectorXd &f) const
      {
        ++*solves;
        std::vector<double> r;
        try
          {
            misfit_of(*problem, s0 * std::abs(x[0]), a0 * std::abs(x[1]), &r);
          }
        catch (const continuum::ConvergenceFailure &)
          {
            ++*failures;
            f = Eigen::VectorXd::Constant(values(), penalty);
            return 0;
          }
        f = Eigen::Map<const Eigen::VectorXd>(r.data(), static_cast<Eigen::Index>(r.size()));
        return 0;
      }

      const InverseFitProblem *problem;
      double s0, a0;
      double penalty;         ///< each residual of a run that failed
      unsigned int *solves;   // shared by the copies Eigen makes
      unsigned int *failures; // the same
    };

    std::string status_name(Eigen::LevenbergMarquardtSpace::Status status)
    {
      using namespace Eigen::LevenbergMarquardtSpace;
      switch (status)
        {
        case RelativeReductionTooSmall:
          return "converged: relative reduction of the misfit below ftol";
        case RelativeErrorTooSmall:
          return "converged: relative change of the parameters below xtol";
        case RelativeErrorAndReductionTooSmall:
          return "converged: both below tolerance";
        case CosinusTooSmall:
          return "converged: residuals orthogonal to the Jacobian";
        case TooManyFunctionEvaluation:
          return "stopped: too many continuum runs";
        default:
          return "stopped: status " + std::to_string(int(status));
        }
    }

    /// The intervals, correlation and valley of @p fit from the curvature
    /// of the sum of squares (fit_inversely's documentation).
    void set_intervals(const InverseFitProblem &problem, std::size_t m, InverseFit &fit)
    {
      if (m <= 2)
        {
          fit.interval_note = "two residuals or fewer: no interval for two parameters";
          return;
        }
      const double h = 0.05;
      const double ln_s = std::log(fit.segregation_length);
      const double ln_a = std::log(fit.diffusion_coefficient);
      const auto sum_of_squares = [&](double du_s, double du_a) {
        ++fit.solves;
        const double rms = misfit_of(problem, std::exp(ln_s + du_s), std::exp(ln_a + du_a));
        return double(m) * rms * rms;
      };
      const double f0 = double(m) * fit.misfit * fit.misfit;
      // F at u + h (i, j), i and j in -1, 0, 1: second differences, the
      // mixed one central too (the valley makes H nearly singular, where a
      // one-sided difference's error can turn its smaller eigenvalue negative).
      double f[3][3];
      f[1][1] = f0;
      try
        {
          for (int i = -1; i <= 1; ++i)
            for (int j = -1; j <= 1; ++j)
              if (i != 0 || j != 0)
                f[i + 1][j + 1] = sum_of_squares(i * h, j * h);
        }
      catch (const continuum::ConvergenceFailure &error)
        {
          ++fit.failed_solves;
          fit.interval_note = std::string("a run about the fit failed: ") + error.what();
          return;
        }
      Eigen::Matrix2d curvature;
      curvature(0, 0) = (f[2][1] - 2 * f0 + f[0][1]) / (h * h);
      curvature(1, 1) = (f[1][2] - 2 * f0 + f[1][0]) / (h * h);
      curvature(0, 1) = curvature(1, 0) = (f[2][2] - f[2][0] - f[0][2] + f[0][0]) / (4 * h * h);
      const Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d> eigen(curvature);
      const Eigen::Vector2d softest = eigen.eigenvectors().col(0);
      fit.valley_slope = softest[1] / softest[0];
      if (!(eigen.eigenvalues()[0] > 0))
        {
          fit.interval_note = "the misfit is not curved upwards in every direction at the fit "
                              "(a valley or a saddle): S and A are not separately fixed";
          return;
        }
      const Eigen::Matrix2d covariance = 2 * f0 / double(m - 2) * curvature.inverse();
      const double t = student_t_95(m - 2);
      const double half_s = t * std::sqrt(covariance(0, 0));
      const double half_a = t * std::sqrt(covariance(1, 1));
      fit.segregation_length_low = std::exp(ln_s - half_s);
      fit.segregation_length_high = std::exp(ln_s + half_s);
      fit.diffusion_coefficient_low = std::exp(ln_a - half_a);
      fit.diffusion_coefficient_high = std::exp(ln_a + half_a);
      fit.correlation = covariance(0, 1) / std::sqrt(covariance(0, 0) * covariance(1, 1));
      fit.identifiable = std::abs(fit.correlation) < 0.99;
      if (!fit.identifiable)
        fit.interval_note = "S and A trade off along a valley of the misfit (correlation of "
                            "ln S and ln A beyond 0.99): only a combination of them is fixed";
    }
  } // namespace

  InverseFit fit_inversely(const InverseFitProblem &problem, double s0, double a0,
                           unsigned int maximum_runs)
  {
    if (!(s0 > 0 && a0 > 0))
      throw std::invalid_argument("the inverse fit starts from S > 0 and A > 0");
    if (maximum_runs == 0)
      throw std::invalid_argument("the inverse fit needs at least one continuum run");
    if (problem.times.empty() ||
        (!problem.observer && problem.times.size() != problem.targets.size()))
      throw std::invalid_argument("the inverse fit needs one target per time");
    InverseFit fit;
    std::vector<double> start;
    fit.misfit_at_start = misfit_of(problem, s0, a0, &start);
    fit.solves = 1;
    // Ten times the start's largest residual: far above any misfit a
    // converged run near the path could have.
    const double penalty = 10 * std::max(1e-300, *std::max_element(start.begin(), start.end()));
    Residuals residuals(problem, s0, a0, static_cast<int>(start.size()), penalty, &fit.solves,
                        &fit.failed_solves);
    Eigen::NumericalDiff<Residuals> differences(residuals, 1e-4); // steps of 1 %
    Eigen::VectorXd x = Eigen::VectorXd::Ones(2);
    Eigen::LevenbergMarquardt<Eigen::NumericalDiff<Residuals>> optimiser(differences);
    optimiser.setXtol(1e-3);
    optimiser.setFtol(1e-4);
    optimiser.setMaxfev(maximum_runs);
    fit.status = status_name(optimiser.minimize(x));
    fit.segregation_length = s0 * std::abs(x[0]);
    fit.diffusion_coefficient = a0 * std::abs(x[1]);
    fit.misfit = misfit_of(problem, fit.segregation_length, fit.diffusion_coefficient);
    ++fit.solves;
    set_intervals(problem, start.size(), fit);
    return fit;
  }
} // namespace coupling
