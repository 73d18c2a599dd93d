#include <coupling/inverse_fit.h>

#include <Eigen/Core>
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
    return fit;
  }
} // namespace coupling
