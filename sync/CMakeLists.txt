# Stage not built yet: an empty interface library so that dependants configure.
add_library(smalab_sync INTERFACE)
target_link_libraries(smalab_sync INTERFACE smalab_core)
