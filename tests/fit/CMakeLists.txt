add_executable(test_fit test_fit.c)
target_include_directories(test_fit PRIVATE ${PROJECT_SOURCE_DIR}/tests)
target_link_libraries(test_fit PRIVATE smalab_fit smalab_core PkgConfig::CJSON ${MATH_LIBRARY})
add_test(NAME fit_units COMMAND test_fit units)
# End to end through the program: samples rendered --as-built / nominal, fitted.
foreach(part as_built nominal linear)
  add_test(NAME fit_${part} COMMAND test_fit ${part} $<TARGET_FILE:smalab>)
  set_tests_properties(fit_${part} PROPERTIES TIMEOUT 300)
endforeach()
