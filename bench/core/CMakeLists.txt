# bench_format_number: core_format_number against snprintf("%.10g") (issue 17).
add_executable(bench_format_number bench_format_number.c)
target_link_libraries(bench_format_number PRIVATE smalab_core)
