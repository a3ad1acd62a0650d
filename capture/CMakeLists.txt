# capture: video in/out (OpenCV shim, the project's only C++ file), the
# Edgertronic sidecar and the frame clock.
add_library(smalab_capture STATIC reader.c writer.c sidecar.c clock.c cv_shim.cpp)
target_include_directories(smalab_capture PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_include_directories(smalab_capture PRIVATE ${OPENCV_INCLUDE_DIR})
target_link_libraries(smalab_capture PUBLIC smalab_core Threads::Threads ${MATH_LIBRARY}
                      PRIVATE ${OPENCV_LIBRARIES})
