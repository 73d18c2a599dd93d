# Measurements, not tests: run by hand or by the scripts beside them.
add_executable(dem_accuracy dem_accuracy.cc)
target_link_libraries(dem_accuracy PRIVATE dem)

# The LIGGGHTS reference scene in this engine, for dem_vs_liggghts.py.
add_executable(dem_drum_scene drum_scene.cc)
target_link_libraries(dem_drum_scene PRIVATE dem nlohmann_json::nlohmann_json)

# The cost of coarse-graining a 50,000-particle snapshot (docs/performance.md).
add_executable(coarse_graining_speed coarse_graining_speed.cc)
target_link_libraries(coarse_graining_speed coupling)
deal_ii_setup_target(coarse_graining_speed)
