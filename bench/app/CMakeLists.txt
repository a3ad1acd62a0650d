# bench_run: `smalab run` end to end on a 640x512, 100 fps, 25 s sample. The
# pipeline's sources are compiled in (the smalab program itself has no library).
file(GLOB BENCH_APP_SOURCES CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/app/*.c)
list(REMOVE_ITEM BENCH_APP_SOURCES ${PROJECT_SOURCE_DIR}/app/main.c
     ${PROJECT_SOURCE_DIR}/app/module_calls.c)
set(BENCH_APP_LIBS smalab_core smalab_capture smalab_tracking smalab_sync smalab_model
    smalab_sensing smalab_score smalab_plot smalab_samples smalab_fit Threads::Threads)
add_executable(bench_run bench_run.c ${BENCH_APP_SOURCES})
target_include_directories(bench_run PRIVATE ${PROJECT_SOURCE_DIR}/app)
target_link_libraries(bench_run PRIVATE ${BENCH_APP_LIBS})
# bench_static: `simulate --static --sweep` of 100 tapered designs vs one dynamic run.
add_executable(bench_static bench_static.c ${BENCH_APP_SOURCES})
target_include_directories(bench_static PRIVATE ${PROJECT_SOURCE_DIR}/app)
target_link_libraries(bench_static PRIVATE ${BENCH_APP_LIBS})
add_executable(bench_startup bench_startup.c)
target_compile_definitions(bench_startup PRIVATE SMALAB_PROGRAM="$<TARGET_FILE:smalab>")
