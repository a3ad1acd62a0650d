foreach(name length regressors model)
  add_executable(test_sensing_${name} test_sensing_${name}.c)
  target_include_directories(test_sensing_${name} PRIVATE ${PROJECT_SOURCE_DIR}/tests)
  target_link_libraries(test_sensing_${name} PRIVATE smalab_sensing smalab_core ${MATH_LIBRARY})
  add_test(NAME sensing_${name} COMMAND test_sensing_${name})
endforeach()
# End to end on `smalab sample` recordings (runs the built program).
add_executable(test_sensing_e2e test_sensing_e2e.c)
target_include_directories(test_sensing_e2e PRIVATE ${PROJECT_SOURCE_DIR}/tests)
target_link_libraries(test_sensing_e2e PRIVATE smalab_sensing smalab_core ${MATH_LIBRARY})
add_test(NAME sensing_e2e COMMAND test_sensing_e2e $<TARGET_FILE:smalab>)
set_tests_properties(sensing_e2e PROPERTIES TIMEOUT 300)
# The observer: the Kalman filter against the Riccati closed form, and on
# rendered as-built samples against their truth (runs the built program).
add_executable(test_sensing_observer test_sensing_observer.c)
target_include_directories(test_sensing_observer PRIVATE ${PROJECT_SOURCE_DIR}/tests
                           ${PROJECT_SOURCE_DIR}/sensing)
target_link_libraries(test_sensing_observer PRIVATE smalab_sensing smalab_core PkgConfig::CJSON
                      ${MATH_LIBRARY})
add_test(NAME sensing_observer COMMAND test_sensing_observer $<TARGET_FILE:smalab>)
set_tests_properties(sensing_observer PROPERTIES TIMEOUT 900)
# The calibration through the internal header (model_internal.h).
add_executable(test_sensing_calibration test_sensing_calibration.c)
target_include_directories(test_sensing_calibration PRIVATE ${PROJECT_SOURCE_DIR}/tests
                           ${XGBOOST_INCLUDE_DIR})
target_link_libraries(test_sensing_calibration PRIVATE smalab_sensing smalab_core ${MATH_LIBRARY})
add_test(NAME sensing_calibration COMMAND test_sensing_calibration)
# Issue 16's goal on as-built samples, leave one waveform out, with --fit
# (runs the built program).
add_executable(test_sensing_heldout test_sensing_heldout.c)
target_include_directories(test_sensing_heldout PRIVATE ${PROJECT_SOURCE_DIR}/tests)
target_link_libraries(test_sensing_heldout PRIVATE smalab_sensing smalab_core PkgConfig::CJSON
                      ${MATH_LIBRARY})
add_test(NAME sensing_heldout COMMAND test_sensing_heldout $<TARGET_FILE:smalab>)
set_tests_properties(sensing_heldout PROPERTIES TIMEOUT 900)
