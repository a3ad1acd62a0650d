# samples: the synthetic-recording generator behind `smalab sample`.
add_library(smalab_samples STATIC sample.c plan.c shape.c wire_log.c manifests.c truth_video.c scene.c disturb.c motion.c trajectory.c powerlog.c rng.c
            as_built.c)
target_include_directories(smalab_samples PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(smalab_samples PUBLIC smalab_core
                      PRIVATE smalab_capture smalab_model apriltag::apriltag apriltag::apriltag-utils PkgConfig::CJSON ${MATH_LIBRARY})
