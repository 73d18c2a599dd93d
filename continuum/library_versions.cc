#include <continuum/library_versions.h>

#include <deal.II/base/config.h>

#include <mpi.h>
#include <petscversion.h>

namespace continuum
{
  std::map<std::string, std::string> library_versions()
  {
    int mpi_major = 0;
    int mpi_minor = 0;
    MPI_Get_version(&mpi_major, &mpi_minor);
    return {
        {"deal.II", DEAL_II_PACKAGE_VERSION},
        {"PETSc", std::to_string(PETSC_VERSION_MAJOR) + "." + std::to_string(PETSC_VERSION_MINOR) +
                      "." + std::to_string(PETSC_VERSION_SUBMINOR)},
        {"MPI standard", std::to_string(mpi_major) + "." + std::to_string(mpi_minor)},
    };
  }
} // namespace continuum
