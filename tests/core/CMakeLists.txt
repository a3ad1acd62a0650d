add_executable(test_core_output test_core_output.c)
target_include_directories(test_core_output PRIVATE ${PROJECT_SOURCE_DIR}/tests)
target_link_libraries(test_core_output PRIVATE smalab_core)
add_test(NAME core_output COMMAND test_core_output)
