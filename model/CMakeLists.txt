# Stage not built yet: an empty interface library so that dependants configure.
add_library(smalab_model INTERFACE)
target_link_libraries(smalab_model INTERFACE smalab_core)
