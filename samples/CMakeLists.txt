# Stage not built yet: an empty interface library so that dependants configure.
add_library(smalab_samples INTERFACE)
target_link_libraries(smalab_samples INTERFACE smalab_core)
