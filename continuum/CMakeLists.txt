# The continuum solver on deal.II (with PETSc).
add_library(continuum
  flowing_layer.cc
  segregation_problem.cc
  library_versions.cc
)
deal_ii_setup_target(continuum)
target_link_libraries(continuum base)
