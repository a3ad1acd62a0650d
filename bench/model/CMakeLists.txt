# ---- SMA/linear actuator benchmark (issue 5) --------------------------------
add_executable(bench_linear bench_linear.c)
target_link_libraries(bench_linear PRIVATE smalab_model)
# ---- end of the SMA/linear block --------------------------------------------

# ---- beams: dynamic Cosserat unimorph benchmark (issue 7) -------------------
add_executable(bench_cosserat bench_cosserat.c)
target_link_libraries(bench_cosserat PRIVATE smalab_model)
# ---- end of the beams block -------------------------------------------------
