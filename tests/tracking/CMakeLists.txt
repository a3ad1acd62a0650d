add_executable(test_tracking_beam test_tracking_beam.c)
target_include_directories(test_tracking_beam PRIVATE ${PROJECT_SOURCE_DIR}/tests)
target_link_libraries(test_tracking_beam PRIVATE smalab_tracking smalab_capture apriltag::apriltag apriltag::apriltag-utils ${MATH_LIBRARY})
add_test(NAME tracking_beam COMMAND test_tracking_beam)

# Our sub-pixel refinement against OpenCV's centroids on rendered truth.
add_executable(test_tracking_centroid test_tracking_centroid.c)
target_include_directories(test_tracking_centroid PRIVATE ${PROJECT_SOURCE_DIR}/tests)
target_link_libraries(test_tracking_centroid PRIVATE smalab_tracking apriltag::apriltag ${MATH_LIBRARY})
add_test(NAME tracking_centroid COMMAND test_tracking_centroid)

add_executable(test_tracking_cli test_tracking_cli.c)
target_include_directories(test_tracking_cli PRIVATE ${PROJECT_SOURCE_DIR}/tests)
target_link_libraries(test_tracking_cli PRIVATE smalab_capture smalab_core apriltag::apriltag
                      apriltag::apriltag-utils PkgConfig::CJSON ${MATH_LIBRARY})
add_test(NAME tracking_cli COMMAND test_tracking_cli $<TARGET_FILE:smalab>)

# On `smalab sample` recordings (needs the samples stage).
if(EXISTS ${PROJECT_SOURCE_DIR}/samples/samples.h)
  add_executable(test_tracking_samples test_tracking_samples.c)
  target_include_directories(test_tracking_samples PRIVATE ${PROJECT_SOURCE_DIR}/tests)
  target_link_libraries(test_tracking_samples PRIVATE smalab_core PkgConfig::CJSON ${MATH_LIBRARY})
  add_test(NAME tracking_samples COMMAND test_tracking_samples $<TARGET_FILE:smalab>)
endif()

# OpenCV's labelling (cv_shim) against a flood fill, region for region.
add_executable(test_tracking_components test_tracking_components.c)
target_include_directories(test_tracking_components PRIVATE ${PROJECT_SOURCE_DIR}/tests)
target_link_libraries(test_tracking_components PRIVATE smalab_tracking ${MATH_LIBRARY})
add_test(NAME tracking_components COMMAND test_tracking_components)

# A limited-range video tracked with its gray made on demand = with the whole gray.
add_executable(test_tracking_on_demand test_tracking_on_demand.c)
target_include_directories(test_tracking_on_demand PRIVATE ${PROJECT_SOURCE_DIR}/tests)
target_link_libraries(test_tracking_on_demand PRIVATE smalab_tracking smalab_capture apriltag::apriltag apriltag::apriltag-utils ${MATH_LIBRARY})
add_test(NAME tracking_on_demand COMMAND test_tracking_on_demand)
