add_executable(test_samples test_samples.c test_samples_truth.c)
target_include_directories(test_samples PRIVATE ${PROJECT_SOURCE_DIR}/tests)
target_link_libraries(test_samples PRIVATE smalab_samples smalab_capture smalab_sync
                      PkgConfig::CJSON ${MATH_LIBRARY})
# Byte-identical output is checked on the program itself, run twice.
add_test(NAME samples_determinism COMMAND test_samples determinism $<TARGET_FILE:smalab>)
foreach(part formats truth linear multirate as_built)
  add_test(NAME samples_${part} COMMAND test_samples ${part})
endforeach()
