# ---- SMA material, heat transfer, linear actuator (issue 5) ----------------
# Real data for validation lives outside the project (../shared/data); the
# tests that use it receive the folder and skip when it is absent.
set(SMALAB_SHARED_DATA ${PROJECT_SOURCE_DIR}/../shared/data)
foreach(t test_sma_partials test_sma_jump test_heat_convection test_waveform_drive
          test_linear_step test_linear_energy test_sma_flexinol test_linear_recorded)
  add_executable(${t} ${t}.c)
  target_include_directories(${t} PRIVATE ${PROJECT_SOURCE_DIR}/tests)
  target_link_libraries(${t} PRIVATE smalab_model)
  add_test(NAME model_${t} COMMAND ${t} ${SMALAB_SHARED_DATA})
endforeach()
# ---- end of the SMA/linear block --------------------------------------------

# ---- beams: static and dynamic Cosserat unimorph (issues 6, 7) --------------
foreach(t test_beam_static test_cosserat_rod test_unimorph_dynamic test_beam_series
          test_beam_holders test_beam_holders_dynamic test_unimorph_from_rest test_beam_design)
  add_executable(${t} ${t}.c)
  target_include_directories(${t} PRIVATE ${PROJECT_SOURCE_DIR}/tests)
  target_link_libraries(${t} PRIVATE smalab_model)
  add_test(NAME model_${t} COMMAND ${t})
endforeach()
# ---- end of the beams block -------------------------------------------------
