add_library(smalab_plot STATIC canvas.c font.c png.c ticks.c figure.c figure_legend.c figures.c
            overlay.c)
target_include_directories(smalab_plot PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(smalab_plot
  PUBLIC smalab_core
  PRIVATE PkgConfig::OSMESA PkgConfig::FREETYPE PkgConfig::FONTCONFIG PkgConfig::PNG ${MATH_LIBRARY})
