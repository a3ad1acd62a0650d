# tracking: bright markers with sub-pixel centroids and identity along the
# beam, AprilTag calibration, the beam frame, and the output writers. The
# detection's pixel work goes through OpenCV core + imgproc (cv_shim.cpp).
add_library(smalab_tracking STATIC blob.c edge_fit.c track.c track_detect.c track_chain.c track_follow.c
            rest.c beam_frame.c apriltag_scale.c write.c tiles.c cv_shim.cpp)
target_include_directories(smalab_tracking PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(smalab_tracking PUBLIC smalab_core
                      PRIVATE apriltag::apriltag apriltag::apriltag-utils PkgConfig::LAPACKE PkgConfig::CJSON ${MATH_LIBRARY}
                      ${OPENCV_core_LIBRARY} ${OPENCV_imgproc_LIBRARY})
target_include_directories(smalab_tracking PRIVATE ${OPENCV_INCLUDE_DIR})
