add_executable(test_score test_score.c)
target_include_directories(test_score PRIVATE ${PROJECT_SOURCE_DIR}/tests)
target_link_libraries(test_score PRIVATE smalab_score PkgConfig::CJSON)
add_test(NAME score_metrics COMMAND test_score ${CMAKE_CURRENT_BINARY_DIR}/score_out)
