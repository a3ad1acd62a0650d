# tracking: bright markers with sub-pixel centroids and identity along the
# beam, AprilTag calibration, the beam frame, and the output writers.
add_library(smalab_tracking STATIC blob.c track.c track_detect.c track_chain.c track_follow.c rest.c beam_frame.c apriltag_scale.c write.c)
target_include_directories(smalab_tracking PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(smalab_tracking PUBLIC smalab_core
                      PRIVATE apriltag::apriltag PkgConfig::LAPACKE PkgConfig::CJSON ${MATH_LIBRARY})
