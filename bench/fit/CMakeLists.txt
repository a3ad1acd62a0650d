# bench_fit: `smalab fit`, 3 parameters on 2 recordings of 40 s (goal <= 60 s wall
# on 2 cores), against the same fit on one thread.
add_executable(bench_fit bench_fit.c)
target_include_directories(bench_fit PRIVATE ${PROJECT_SOURCE_DIR}/tests)
target_link_libraries(bench_fit PRIVATE smalab_core PkgConfig::CJSON)
target_compile_definitions(bench_fit PRIVATE SMALAB_BIN="$<TARGET_FILE:smalab>")
add_dependencies(bench_fit smalab)
