# ---- SMA/linear actuator benchmark (issue 5) --------------------------------
add_executable(bench_linear bench_linear.c)
target_link_libraries(bench_linear PRIVATE smalab_model)
# ---- end of the SMA/linear block --------------------------------------------
