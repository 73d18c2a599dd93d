# From particles to the continuum, and the pipeline behind run_case.
add_library(coupling
  bed_mesh.cc
  case_parameters.cc
  coarse_graining.cc
  coarse_graining_io.cc
  coarse_graining_stage.cc
  command_line.cc
  comparison_stage.cc
  continuum_stage.cc
  dem_stage.cc
  fit_stage.cc
  inverse_fit.cc
  kinematic_fit.cc
  lammps_dump.cc
  diffusion_fit.cc
  field_comparison.cc
  pipeline.cc
)
# Plain signature: deal_ii_setup_target links with it.
target_link_libraries(coupling dem continuum nlohmann_json::nlohmann_json)
deal_ii_setup_target(coupling)

execute_process(COMMAND git rev-parse --short HEAD
                WORKING_DIRECTORY ${CMAKE_SOURCE_DIR}
                OUTPUT_VARIABLE DRUM_GIT_REVISION OUTPUT_STRIP_TRAILING_WHITESPACE
                ERROR_QUIET)
if(NOT DRUM_GIT_REVISION)
  set(DRUM_GIT_REVISION unknown)
endif()
set_source_files_properties(pipeline.cc PROPERTIES COMPILE_DEFINITIONS
  "DRUM_PROJECT_VERSION=\"${PROJECT_VERSION}\";DRUM_GIT_REVISION=\"${DRUM_GIT_REVISION}\";DRUM_SCRIPTS=\"${CMAKE_SOURCE_DIR}/scripts\"")
