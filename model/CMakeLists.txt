# Two helpers add files here side by side (SMA/linear: sma_*.c, linear_*.c;
# beams: beam_*.c, cosserat_*.c), so sources are globbed.
file(GLOB MODEL_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.c)
if(MODEL_SOURCES)
  add_library(smalab_model STATIC ${MODEL_SOURCES})
  target_include_directories(smalab_model PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
  target_link_libraries(smalab_model PUBLIC smalab_core SUNDIALS::cvode SUNDIALS::kinsol
                        SUNDIALS::nvecserial SUNDIALS::sunlinsoldense SUNDIALS::sunmatrixdense
                        ${MATH_LIBRARY})
else()
  add_library(smalab_model INTERFACE)
  target_link_libraries(smalab_model INTERFACE smalab_core)
endif()
