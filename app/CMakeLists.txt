# app/ files are owned by several people: sources are globbed.
file(GLOB APP_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.c)
add_executable(smalab ${APP_SOURCES})
target_link_libraries(smalab PRIVATE smalab_core smalab_capture smalab_tracking smalab_sync
                      smalab_model smalab_sensing smalab_score smalab_plot smalab_samples smalab_fit
                      Threads::Threads)
set_target_properties(smalab PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR})
