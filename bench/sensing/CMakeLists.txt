add_executable(bench_forest bench_forest.c)
target_link_libraries(bench_forest PRIVATE smalab_sensing smalab_core ${MATH_LIBRARY})
