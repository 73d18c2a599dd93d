# The particle engine: standard library, Eigen, OpenMP and HDF5 only, never deal.II.
add_library(dem
  contact_law.cc
  drum_observables.cc
  drum_run.cc
  drum_setup.cc
  lammps_data.cc
  neighbor_search.cc
  parameters.cc
  particle_set.cc
  particle_xdmf.cc
  simulation.cc
  simulation_checkpoint.cc
  stability.cc
  test_scenes.cc
  walls.cc
)
target_link_libraries(dem PUBLIC base Eigen3::Eigen OpenMP::OpenMP_CXX MPI::MPI_C)
# No fused multiply-adds chosen by the optimiser: with them the rounding of a
# contact force depends on how the compiler inlined the loop around it, so a
# change of code layout (or of the thread count's schedule) would change the
# bits of a run.
target_compile_options(dem PRIVATE -ffp-contract=off)
