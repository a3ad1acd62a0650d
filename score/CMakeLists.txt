add_library(smalab_score STATIC score.c)
target_include_directories(smalab_score PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(smalab_score PUBLIC smalab_core PRIVATE PkgConfig::CJSON ${MATH_LIBRARY})
