# End-to-end tests of the `smalab` program (they run the built binary).
add_executable(test_app_run_errors test_app_run_errors.c)
target_include_directories(test_app_run_errors PRIVATE ${PROJECT_SOURCE_DIR}/tests)
add_test(NAME app_run_errors COMMAND test_app_run_errors $<TARGET_FILE:smalab>)
add_executable(test_app_run_sample test_app_run_sample.c)
target_include_directories(test_app_run_sample PRIVATE ${PROJECT_SOURCE_DIR}/tests)
target_link_libraries(test_app_run_sample PRIVATE smalab_core PkgConfig::CJSON)
add_test(NAME app_run_sample COMMAND test_app_run_sample $<TARGET_FILE:smalab>)
set_tests_properties(app_run_sample PROPERTIES TIMEOUT 120)
