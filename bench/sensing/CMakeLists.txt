add_executable(bench_forest bench_forest.c)
target_link_libraries(bench_forest PRIVATE smalab_sensing smalab_core ${MATH_LIBRARY})
# bench_sensing_heldout: a script (renders, trains, runs scikit-learn when installed).
configure_file(bench_sensing_heldout.sh ${CMAKE_CURRENT_BINARY_DIR}/bench_sensing_heldout @ONLY
               FILE_PERMISSIONS OWNER_READ OWNER_WRITE OWNER_EXECUTE GROUP_READ GROUP_EXECUTE
                                WORLD_READ WORLD_EXECUTE)
