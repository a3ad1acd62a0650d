foreach(name logs led align)
  add_executable(test_sync_${name} test_sync_${name}.c)
  target_include_directories(test_sync_${name} PRIVATE ${PROJECT_SOURCE_DIR}/tests)
  target_link_libraries(test_sync_${name} PRIVATE smalab_sync PkgConfig::CJSON)
  add_test(NAME sync_${name} COMMAND test_sync_${name})
endforeach()

# On recordings written by samples/ (`smalab sample`): decoding through capture/.
add_executable(test_sync_samples test_sync_samples.c)
target_include_directories(test_sync_samples PRIVATE ${PROJECT_SOURCE_DIR}/tests)
target_link_libraries(test_sync_samples PRIVATE smalab_sync smalab_samples smalab_capture
                      PkgConfig::CJSON)
add_test(NAME sync_samples COMMAND test_sync_samples)
