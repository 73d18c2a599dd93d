add_executable(run_case run_case.cc)
target_link_libraries(run_case coupling)
deal_ii_setup_target(run_case)

add_executable(compare_runs compare_runs.cc)
target_link_libraries(compare_runs coupling)
deal_ii_setup_target(compare_runs)
