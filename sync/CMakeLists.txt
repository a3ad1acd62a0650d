add_library(smalab_sync STATIC log.c log_dlog.c log_csv.c current_scan.c hinge.c zero.c led.c align.c
            run.c)
target_include_directories(smalab_sync PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(smalab_sync PUBLIC smalab_core PRIVATE PkgConfig::CJSON ${MATH_LIBRARY})
