// run_case: the command-line entry point of the drum segregation framework.
// Everything it does lives in coupling::run_case so that tests can drive it too.

#include <coupling/pipeline.h>

#include <deal.II/base/mpi.h>

#include <iostream>

int main(int argc, char **argv)
{
  // MPI and PETSc for the continuum stage (one process, one thread for
  // deal.II's own tasks; the DEM and the coarse-graining use OpenMP).
  dealii::Utilities::MPI::MPI_InitFinalize mpi(argc, argv, 1);
  return coupling::run_case(std::vector<std::string>(argv + 1, argv + argc), std::cout, std::cerr);
}
