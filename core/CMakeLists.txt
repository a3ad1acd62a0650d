add_library(smalab_core STATIC error.c series.c output.c output_guard.c csv.c progress.c actuator.c manifest_yaml.c actuator_manifest.c recording_manifest.c)
target_include_directories(smalab_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR} ${CSV_INCLUDE_DIR})
target_link_libraries(smalab_core PUBLIC PkgConfig::YAML PkgConfig::CJSON ${CSV_LIBRARY} ${MATH_LIBRARY})
