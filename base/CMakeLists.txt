# What every layer shares: errors, ranges, enum names, atomic files, HDF5
# files, progress reports, physical constants. Standard library and HDF5 only.
add_library(base
  atomic_file.cc
  hdf5_file.cc
  progress_reporter.cc
  range.cc
)
target_link_libraries(base PUBLIC MPI::MPI_C ${HDF5_C_LIBRARIES})
target_include_directories(base SYSTEM PUBLIC ${HDF5_C_INCLUDE_DIRS})
target_compile_definitions(base PUBLIC ${HDF5_C_DEFINITIONS})
