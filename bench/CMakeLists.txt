# Measurements, not tests: run by hand or by the scripts beside them.
add_executable(dem_accuracy dem_accuracy.cc)
target_link_libraries(dem_accuracy PRIVATE dem)
