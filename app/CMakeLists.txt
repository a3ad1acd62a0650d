# app/ files are owned by several people: sources are globbed.
file(GLOB APP_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.c)
# The program holds main, `simulate` and the shared plumbing, linked only to
# core and model (light libraries): `smalab --help` and `simulate` start
# without loading FFmpeg, OSMesa/LLVM, XGBoost or OpenCV. Every other
# command is in the MODULE smalab_commands (lib/smalab_commands.so), loaded
# by core_module_function when one of them runs (app.h).
set(APP_PROGRAM_SOURCES main.c module_calls.c common.c cmd_simulate.c cmd_simulate_beam.c
    cmd_simulate_static.c simulate_stream.c)
list(TRANSFORM APP_PROGRAM_SOURCES PREPEND ${CMAKE_CURRENT_SOURCE_DIR}/)
set(APP_MODULE_SOURCES ${APP_SOURCES})
list(REMOVE_ITEM APP_MODULE_SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/main.c
     ${CMAKE_CURRENT_SOURCE_DIR}/module_calls.c)

add_library(smalab_commands MODULE ${APP_MODULE_SOURCES})
target_link_libraries(smalab_commands PRIVATE smalab_core smalab_capture smalab_tracking
                      smalab_sync smalab_model smalab_sensing smalab_score smalab_plot
                      smalab_samples smalab_fit Threads::Threads)
# The module's copies of the stage libraries stay private to it.
target_link_options(smalab_commands PRIVATE -Wl,--exclude-libs,ALL)
# Every symbol resolved at link time, except in sanitizer builds: clang puts
# the sanitizer runtime in the program only (the module finds it there when
# loaded), so the module itself has undefined __asan_/__ubsan_ symbols.
if(NOT SMALAB_SANITIZE AND NOT SMALAB_FUZZ)
  target_link_options(smalab_commands PRIVATE -Wl,--no-undefined)
endif()
set_target_properties(smalab_commands PROPERTIES PREFIX "" LIBRARY_OUTPUT_DIRECTORY
                      ${SMALAB_MODULE_OUTPUT_DIR})

add_executable(smalab ${APP_PROGRAM_SOURCES})
target_link_libraries(smalab PRIVATE smalab_core smalab_model PkgConfig::CJSON Threads::Threads)
add_dependencies(smalab smalab_commands)
set_target_properties(smalab PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR})
