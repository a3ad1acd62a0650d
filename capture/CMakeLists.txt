# Stage not built yet: an empty interface library so that dependants configure.
add_library(smalab_capture INTERFACE)
target_link_libraries(smalab_capture INTERFACE smalab_core)
