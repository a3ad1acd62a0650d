add_executable(bench_decode bench_decode.c)
target_link_libraries(bench_decode PRIVATE smalab_capture)
target_include_directories(bench_decode PRIVATE ${PROJECT_SOURCE_DIR}/capture)
