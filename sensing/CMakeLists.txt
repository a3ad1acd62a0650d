# Stage not built yet: an empty interface library so that dependants configure.
add_library(smalab_sensing INTERFACE)
target_link_libraries(smalab_sensing INTERFACE smalab_core)
