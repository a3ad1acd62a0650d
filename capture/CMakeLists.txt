# capture: video in/out through FFmpeg's libraries (av_video.c), the
# Edgertronic sidecar and the frame clock.
add_library(smalab_capture STATIC reader.c writer.c sidecar.c clock.c av_video.c)
target_include_directories(smalab_capture PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(smalab_capture PUBLIC smalab_core Threads::Threads ${MATH_LIBRARY}
                      PRIVATE PkgConfig::LIBAV)
