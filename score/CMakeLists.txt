# Stage not built yet: an empty interface library so that dependants configure.
add_library(smalab_score INTERFACE)
target_link_libraries(smalab_score INTERFACE smalab_core)
