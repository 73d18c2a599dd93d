find_package(GTest REQUIRED)
include(GoogleTest)

# One OpenMP thread per test: ctest -j2 runs two at once on two cores, and
# OpenMP threads that spin at barriers on shared cores slow each other 100-fold.
set(DRUM_TEST_ENVIRONMENT
  "OMP_NUM_THREADS=1;OMPI_ALLOW_RUN_AS_ROOT=1;OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1")

# drum_add_test(NAME LABEL unit|physics|case SOURCES ... LIBRARIES ... [DEAL_II] [MPI_MAIN])
# One GoogleTest executable; each of its tests becomes a CTest test with LABEL.
# MPI_MAIN: a main that initialises MPI and PETSc (support/mpi_main.cc).
function(drum_add_test name)
  cmake_parse_arguments(PARSE_ARGV 1 ARG "DEAL_II;MPI_MAIN" "LABEL" "SOURCES;LIBRARIES")
  if(ARG_MPI_MAIN)
    add_executable(${name} ${ARG_SOURCES} support/mpi_main.cc)
    set(main GTest::gtest)
  else()
    add_executable(${name} ${ARG_SOURCES})
    set(main GTest::gtest_main)
  endif()
  # Plain signature throughout: deal_ii_setup_target links with it.
  target_link_libraries(${name} ${main} ${ARG_LIBRARIES})
  if(ARG_DEAL_II)
    deal_ii_setup_target(${name})
  endif()
  gtest_discover_tests(${name}
    PROPERTIES LABELS ${ARG_LABEL} ENVIRONMENT "${DRUM_TEST_ENVIRONMENT}"
    DISCOVERY_TIMEOUT 60)
endfunction()

drum_add_test(test_dem_io LABEL unit LIBRARIES dem SOURCES
  dem/test_atomic_file.cc dem/test_hdf5_file.cc dem/test_lammps_data.cc dem/test_parameters.cc
  dem/test_particle_xdmf.cc
  dem/test_progress_reporter.cc)

drum_add_test(test_dem_physics LABEL physics LIBRARIES dem SOURCES
  dem/test_collision.cc dem/test_impact.cc dem/test_motion.cc dem/test_contact_detection.cc
  dem/test_hertz_mindlin.cc
  dem/test_drum_setup.cc dem/test_checkpoint.cc dem/test_contact_records.cc
  dem/test_drum_observables.cc dem/test_drum_zones.cc)

drum_add_test(test_coupling_parameters LABEL unit LIBRARIES coupling DEAL_II SOURCES
  coupling/test_case_parameters.cc coupling/test_command_line.cc
  coupling/test_coarse_graining_kernel.cc)

drum_add_test(test_coarse_graining LABEL physics LIBRARIES coupling DEAL_II SOURCES
  coupling/test_coarse_graining.cc coupling/test_bed_mesh.cc coupling/test_kinematic_fit.cc
  coupling/test_comparison.cc coupling/test_diffusion_fit.cc)

drum_add_test(test_continuum LABEL physics LIBRARIES continuum coupling DEAL_II MPI_MAIN SOURCES
  continuum/test_flowing_layer.cc continuum/test_segregation_problem.cc
  continuum/test_inverse_fit.cc continuum/test_kinematic_fit_diffusion.cc)

# Two MPI ranks give the answer of one to the solvers' tolerances.
add_executable(test_continuum_mpi continuum/test_segregation_mpi.cc support/mpi_main.cc)
target_link_libraries(test_continuum_mpi GTest::gtest continuum coupling)
deal_ii_setup_target(test_continuum_mpi)
add_test(NAME SegregationProblem.TwoRanksGiveTheAnswerOfOne
  COMMAND mpirun -np 2 --oversubscribe $<TARGET_FILE:test_continuum_mpi>)
set_tests_properties(SegregationProblem.TwoRanksGiveTheAnswerOfOne PROPERTIES
  LABELS physics ENVIRONMENT "${DRUM_TEST_ENVIRONMENT}" TIMEOUT 300)

drum_add_test(test_run_case_cli LABEL case LIBRARIES dem nlohmann_json::nlohmann_json
  SOURCES apps/test_run_case_cli.cc apps/test_run_case_start_state.cc)
target_compile_definitions(test_run_case_cli PRIVATE
  RUN_CASE_EXECUTABLE="$<TARGET_FILE:run_case>" SOURCE_DIR="${CMAKE_SOURCE_DIR}")
add_dependencies(test_run_case_cli run_case)

# particles.xdmf read back as ParaView reads it (VTK's XDMF 3 reader, from
# python3-paraview) against the snapshots, after a short DEM run.
add_test(NAME RunCaseParticlesXdmf.ParaViewReadsTheParticlesOverTime
  COMMAND /usr/bin/python3 "${CMAKE_CURRENT_SOURCE_DIR}/apps/test_particles_xdmf.py"
    $<TARGET_FILE:run_case> "${CMAKE_SOURCE_DIR}/cases/drum_alpha5"
    "${CMAKE_CURRENT_BINARY_DIR}/particles_xdmf")
set_tests_properties(RunCaseParticlesXdmf.ParaViewReadsTheParticlesOverTime PROPERTIES
  LABELS case ENVIRONMENT "${DRUM_TEST_ENVIRONMENT}" TIMEOUT 300)

# The validation figures over runs at two size ratios: the seed's Fig. 7b
# with the least-squares lines through the runs' shares.
add_test(NAME PlotValidation.FitsTheSharesAgainstAlphaThroughTheRunsAverages
  COMMAND /usr/bin/python3 "${CMAKE_CURRENT_SOURCE_DIR}/apps/test_plot_validation.py"
    "${CMAKE_SOURCE_DIR}" "${CMAKE_CURRENT_BINARY_DIR}/plot_validation")
set_tests_properties(PlotValidation.FitsTheSharesAgainstAlphaThroughTheRunsAverages
  PROPERTIES LABELS unit TIMEOUT 120)

# A run's particle snapshot as a LAMMPS data file, read back to the last bit
# and taken by run_case as its Sample/Start state.
add_test(NAME SnapshotToData.TheStoredRunsParticlesBackToTheLastBitAndAsAStartState
  COMMAND /usr/bin/python3 "${CMAKE_CURRENT_SOURCE_DIR}/apps/test_snapshot_to_data.py"
    $<TARGET_FILE:run_case> "${CMAKE_SOURCE_DIR}" "${CMAKE_CURRENT_BINARY_DIR}/snapshot_to_data")
set_tests_properties(SnapshotToData.TheStoredRunsParticlesBackToTheLastBitAndAsAStartState
  PROPERTIES LABELS case ENVIRONMENT "${DRUM_TEST_ENVIRONMENT}" TIMEOUT 120)

# LAMMPS/LIGGGHTS text dumps: the reader; run_case --mode fit on the stored
# dump and on the stored output of this project's DEM; the DEM's lagged snapshots.
drum_add_test(test_lammps_dump LABEL unit LIBRARIES coupling DEAL_II SOURCES
  coupling/test_lammps_dump.cc)
target_compile_definitions(test_lammps_dump PRIVATE SOURCE_DIR="${CMAKE_SOURCE_DIR}")
drum_add_test(test_run_case_stored_runs LABEL case LIBRARIES dem nlohmann_json::nlohmann_json
  SOURCES apps/test_run_case_lammps_dump.cc apps/test_run_case_stored_run.cc
  apps/test_run_case_lagged_snapshots.cc)
target_compile_definitions(test_run_case_stored_runs PRIVATE
  RUN_CASE_EXECUTABLE="$<TARGET_FILE:run_case>" SOURCE_DIR="${CMAKE_SOURCE_DIR}")
add_dependencies(test_run_case_stored_runs run_case)

# Bad input the user can fix (exit status 2, naming the file or the parameter)
# and a full disk (exit status 1 with the message).
drum_add_test(test_run_case_user_input LABEL case LIBRARIES nlohmann_json::nlohmann_json
  SOURCES apps/test_run_case_user_input.cc)
target_compile_definitions(test_run_case_user_input PRIVATE
  RUN_CASE_EXECUTABLE="$<TARGET_FILE:run_case>" SOURCE_DIR="${CMAKE_SOURCE_DIR}")
add_dependencies(test_run_case_user_input run_case)

# compare_runs: the comparison stage's measures between two runs' series.
add_test(NAME compare_runs_measures
  COMMAND /usr/bin/python3 "${CMAKE_CURRENT_SOURCE_DIR}/apps/test_compare_runs.py"
    $<TARGET_FILE:compare_runs> "${CMAKE_CURRENT_SOURCE_DIR}/data/dem_alpha5_n1000_seed1")
set_tests_properties(compare_runs_measures PROPERTIES LABELS unit TIMEOUT 60)

# The LIGGGHTS comparison in brief, our engine only: the pieces fit (bench/README.md).
add_test(NAME dem_vs_liggghts_smoke
  COMMAND "${CMAKE_SOURCE_DIR}/bench/dem_vs_liggghts.py" --smoke --build-dir "${CMAKE_BINARY_DIR}"
          --workdir "${CMAKE_CURRENT_BINARY_DIR}/dem_vs_liggghts_smoke")
set_tests_properties(dem_vs_liggghts_smoke PROPERTIES
  LABELS bench ENVIRONMENT "${DRUM_TEST_ENVIRONMENT}" TIMEOUT 60)

# The speed guard in brief: it builds the engine at HEAD and at the working
# tree and runs both a few steps on the flowing start (timings are no test).
add_test(NAME perf_guard_smoke
  COMMAND "${CMAKE_SOURCE_DIR}/bench/perf_guard.sh" --smoke
          --workdir "${CMAKE_CURRENT_BINARY_DIR}/perf_guard_smoke" HEAD)
set_tests_properties(perf_guard_smoke PROPERTIES
  LABELS bench ENVIRONMENT "${DRUM_TEST_ENVIRONMENT}" TIMEOUT 900)

# The speed-accuracy study's measures on series with known answers.
add_test(NAME speed_accuracy_measures
  COMMAND /usr/bin/python3 "${CMAKE_CURRENT_SOURCE_DIR}/bench/test_speed_accuracy.py")
set_tests_properties(speed_accuracy_measures PROPERTIES LABELS bench TIMEOUT 60)

# The particle engine must build without deal.II (docs/dem.md).
add_test(NAME dem_does_not_include_deal_ii
  COMMAND sh -c "! grep -rnE '#include *<deal[.]II/' '${CMAKE_SOURCE_DIR}/dem'")
set_tests_properties(dem_does_not_include_deal_ii PROPERTIES LABELS unit)

# The base layer stands below every other: neither deal.II nor the engine.
add_test(NAME base_includes_neither_deal_ii_nor_dem
  COMMAND sh -c "! grep -rnE '#include *<(deal[.]II|dem|coupling|continuum)/' '${CMAKE_SOURCE_DIR}/base'")
set_tests_properties(base_includes_neither_deal_ii_nor_dem PROPERTIES LABELS unit)

# docs/parameters.md is generated by run_case --print-parameters and must match it
# (regenerate: build/apps/run_case --print-parameters > docs/parameters.md).
add_test(NAME parameters_doc_is_current
  COMMAND sh -c "'$<TARGET_FILE:run_case>' --print-parameters | diff -u '${CMAKE_SOURCE_DIR}/docs/parameters.md' -")
set_tests_properties(parameters_doc_is_current PROPERTIES LABELS unit)
