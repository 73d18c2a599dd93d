cmake_minimum_required(VERSION 3.20)

# deal.II's configuration sets the compiler flags of its own build; read it
# before project() so that the same compiler is used throughout.
find_package(deal.II 9.4 REQUIRED HINTS ${DEAL_II_DIR} /usr/share/deal.II)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type: Release or Debug")
endif()
deal_ii_initialize_cached_variables()

project(drum_segregation VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)

option(DRUM_NATIVE "Compile for the host processor (-march=native)" ON)
if(DRUM_NATIVE)
  add_compile_options($<$<CONFIG:Release>:-march=native>)
endif()
add_compile_options(-Wall -Wextra $<$<CONFIG:Release>:-O3>)
# deal.II's release flags, which this build takes, do not define NDEBUG: without
# it Eigen checks every index in the particle engine's hot loops (7 % of its time).
add_compile_definitions($<$<CONFIG:Release>:NDEBUG>)

find_program(CCACHE_PROGRAM ccache)
if(CCACHE_PROGRAM)
  set(CMAKE_CXX_COMPILER_LAUNCHER ${CCACHE_PROGRAM})
endif()

find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(OpenMP REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(MPI REQUIRED COMPONENTS C)

# One HDF5 for the whole build: the MPI flavour that deal.II links against.
set(HDF5_PREFER_PARALLEL TRUE)
find_package(HDF5 REQUIRED COMPONENTS C)
if(DEAL_II_WITH_HDF5 AND NOT HDF5_IS_PARALLEL)
  message(FATAL_ERROR "Found serial HDF5 (${HDF5_C_LIBRARIES}); deal.II uses the MPI build. "
                      "Install libhdf5-openmpi-dev and remove the serial flavour from the search path.")
endif()

# The include root is the repository root: #include <dem/hdf5_file.h>.
include_directories(${CMAKE_SOURCE_DIR})

add_subdirectory(base)
add_subdirectory(dem)
add_subdirectory(continuum)
add_subdirectory(coupling)
add_subdirectory(apps)
add_subdirectory(bench)

include(CTest)
if(BUILD_TESTING)
  add_subdirectory(tests)
endif()
