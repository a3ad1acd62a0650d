add_executable(bench_track bench_track.c)
target_link_libraries(bench_track PRIVATE smalab_tracking smalab_capture ${MATH_LIBRARY})
