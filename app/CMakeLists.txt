add_executable(smalab main.c common.c cmd_run.c cmd_track.c cmd_sync.c cmd_simulate.c
               cmd_sensing.c cmd_sample.c)
target_link_libraries(smalab PRIVATE smalab_core smalab_capture smalab_tracking smalab_sync
                      smalab_model smalab_sensing smalab_score smalab_plot smalab_samples
                      Threads::Threads)
set_target_properties(smalab PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR})
