# Stage not built yet: an empty interface library so that dependants configure.
add_library(smalab_tracking INTERFACE)
target_link_libraries(smalab_tracking INTERFACE smalab_core)
