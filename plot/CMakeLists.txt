# Stage not built yet: an empty interface library so that dependants configure.
add_library(smalab_plot INTERFACE)
target_link_libraries(smalab_plot INTERFACE smalab_core)
