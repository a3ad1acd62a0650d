# End-to-end tests of the `smalab` program (they run the built binary).
add_executable(test_app_run_errors test_app_run_errors.c)
target_include_directories(test_app_run_errors PRIVATE ${PROJECT_SOURCE_DIR}/tests)
add_test(NAME app_run_errors COMMAND test_app_run_errors $<TARGET_FILE:smalab>)
