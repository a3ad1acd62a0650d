add_executable(test_plot test_plot.c)
target_include_directories(test_plot PRIVATE ${PROJECT_SOURCE_DIR}/tests)
target_link_libraries(test_plot PRIVATE smalab_plot ${MATH_LIBRARY})
add_test(NAME plot_figures COMMAND test_plot ${CMAKE_CURRENT_BINARY_DIR}/plot_out)
