# Voltage self-sensing: length theory, features, regressors (LAPACKE, CBLAS, XGBoost).
pkg_check_modules(BLAS REQUIRED IMPORTED_TARGET blas)
add_library(smalab_sensing STATIC length.c features.c regressor.c regressor_trees.c dataset.c train.c model_io.c predict.c physics.c stream.c
            calibration.c ekf.c observer.c observer_train.c observer_model.c)
target_include_directories(smalab_sensing PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}
                           PRIVATE ${XGBOOST_INCLUDE_DIR})
target_compile_definitions(smalab_sensing PRIVATE SMALAB_VERSION="${PROJECT_VERSION}")
target_link_libraries(smalab_sensing PUBLIC smalab_core smalab_model
                      PRIVATE ${XGBOOST_LIBRARY} PkgConfig::LAPACKE PkgConfig::BLAS PkgConfig::CJSON ${MATH_LIBRARY})
