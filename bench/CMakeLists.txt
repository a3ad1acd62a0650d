# Benchmarks (built, not run by ctest): `scripts/bench.sh` runs them.
foreach(stage core capture tracking sync model sensing app fit)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${stage}/CMakeLists.txt)
    add_subdirectory(${stage})
  endif()
endforeach()
