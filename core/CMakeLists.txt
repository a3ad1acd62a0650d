add_library(smalab_core STATIC error.c series.c output.c output_guard.c format_number.c csv.c progress.c
            actuator.c manifest_yaml.c actuator_manifest.c actuator_keys.c recording_manifest.c module.c)
target_include_directories(smalab_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR} ${CSV_INCLUDE_DIR})
target_link_libraries(smalab_core PUBLIC PkgConfig::YAML PkgConfig::CJSON ${CSV_LIBRARY} ${MATH_LIBRARY}
                      ${CMAKE_DL_LIBS} Threads::Threads)
# Where core_module_function finds the modules in the build tree.
set(SMALAB_MODULE_OUTPUT_DIR ${CMAKE_BINARY_DIR}/lib CACHE INTERNAL "")
target_compile_definitions(smalab_core PRIVATE SMALAB_BUILD_MODULE_DIR="${SMALAB_MODULE_OUTPUT_DIR}")
