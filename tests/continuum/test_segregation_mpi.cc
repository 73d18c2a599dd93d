// Run under mpirun -np 2: the drum's five-class problem solved on both ranks
// together gives the answer each rank gets alone, to the solvers' tolerances.

#include "segregation_test_cases.h"

#include <gtest/gtest.h>

#include <cmath>
#include <iostream>

namespace
{
  using namespace segregation_test;

  /// Moments of each class over the bed after 0.5 s: its amount and its
  /// first and second moments in x and z.
  std::vector<double> moments_after_half_a_second(MPI_Comm communicator)
  {
    const DrumBed drum;
    continuum::SegregationProblem<2> problem(DrumBed::five_classes(), drum.mesh(3), communicator);
    problem.set_kinematics(drum.kinematics());
    problem.set_initial_concentrations(UniformMixture<2>(5));
    problem.run(0.5, 1, {});
    std::vector<double> moments;
    for (const auto &weight : std::vector<std::function<double(const Point<2> &)>>{
             [](const Point<2> &) { return 1.0; }, [](const Point<2> &x) { return x[0]; },
             [](const Point<2> &x) { return x[1]; }, [](const Point<2> &x) { return x[0] * x[0]; },
             [](const Point<2> &x) { return x[1] * x[1]; }})
      {
        const auto m = problem.integrate(weight);
        moments.insert(moments.end(), m.begin(), m.end());
      }
    return moments;
  }

  TEST(SegregationProblem, TwoRanksGiveTheAnswerOfOne)
  {
    ASSERT_EQ(Utilities::MPI::n_mpi_processes(MPI_COMM_WORLD), 2u) << "run with mpirun -np 2";
    const auto together = moments_after_half_a_second(MPI_COMM_WORLD);
    const auto alone = moments_after_half_a_second(MPI_COMM_SELF);
    double worst = 0;
    for (std::size_t i = 0; i < together.size(); ++i)
      worst = std::max(worst, std::abs(together[i] - alone[i]) / std::abs(alone[i]));
    if (Utilities::MPI::this_mpi_process(MPI_COMM_WORLD) == 0)
      std::cout << "largest relative difference of " << together.size()
                << " moments, 2 ranks against 1: " << worst << "\n";
    EXPECT_LT(worst, 1e-8);
  }
} // namespace
