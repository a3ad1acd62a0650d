add_executable(test_capture test_capture.c)
target_include_directories(test_capture PRIVATE ${PROJECT_SOURCE_DIR}/tests)
target_link_libraries(test_capture PRIVATE smalab_capture)
add_test(NAME capture_all COMMAND test_capture)
