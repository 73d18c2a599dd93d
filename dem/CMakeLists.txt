# The particle engine: standard library, Eigen, OpenMP and HDF5 only, never deal.II.
add_library(dem
  atomic_file.cc
  contact_law.cc
  drum_run.cc
  drum_setup.cc
  hdf5_file.cc
  neighbor_search.cc
  parameters.cc
  particle_set.cc
  progress_reporter.cc
  simulation.cc
  simulation_checkpoint.cc
  stability.cc
  test_scenes.cc
  walls.cc
)
target_link_libraries(dem
  PUBLIC Eigen3::Eigen OpenMP::OpenMP_CXX MPI::MPI_C ${HDF5_C_LIBRARIES})
target_include_directories(dem SYSTEM PUBLIC ${HDF5_C_INCLUDE_DIRS})
target_compile_definitions(dem PUBLIC ${HDF5_C_DEFINITIONS})
