pkg_check_modules(GSL REQUIRED IMPORTED_TARGET gsl)
add_library(smalab_fit STATIC predict.c data.c params.c residuals.c solve.c score.c yaml_out.c
            report.c)
target_include_directories(smalab_fit PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(smalab_fit PUBLIC smalab_model smalab_score smalab_core
                      PRIVATE PkgConfig::GSL PkgConfig::YAML PkgConfig::CJSON Threads::Threads
                      ${MATH_LIBRARY})
