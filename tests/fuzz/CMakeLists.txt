# libFuzzer targets (built only with -DSMALAB_FUZZ=ON and clang). One block
# per parser; each owner keeps to their block.

# --- capture: the Edgertronic sidecar parser (owner: capture) ---
add_executable(fuzz_sidecar fuzz_sidecar.c)
target_link_libraries(fuzz_sidecar PRIVATE smalab_capture)
target_link_options(fuzz_sidecar PRIVATE -fsanitize=fuzzer)
# --- end capture ---

# --- core: recording.yaml / actuator.yaml loading (owner: core) ---
add_executable(fuzz_manifest fuzz_manifest.c)
target_link_libraries(fuzz_manifest PRIVATE smalab_core)
target_link_options(fuzz_manifest PRIVATE -fsanitize=fuzzer)
# --- end core ---

# --- sync: the three power-log readers (owner: sync) ---
foreach(name dlog n6705_csv 14585a_csv)
  add_executable(fuzz_${name} fuzz_${name}.c)
  target_link_libraries(fuzz_${name} PRIVATE smalab_sync)
  target_compile_options(fuzz_${name} PRIVATE -fsanitize=fuzzer)
  target_link_options(fuzz_${name} PRIVATE -fsanitize=fuzzer)
endforeach()
# --- end sync ---

# --- model: waveform specs and --current CSV files; plot: PNG reader (owner: lead) ---
foreach(name model_inputs png)
  add_executable(fuzz_${name} fuzz_${name}.c)
  target_compile_options(fuzz_${name} PRIVATE -fsanitize=fuzzer)
  target_link_options(fuzz_${name} PRIVATE -fsanitize=fuzzer)
endforeach()
target_link_libraries(fuzz_model_inputs PRIVATE smalab_model)
target_link_libraries(fuzz_png PRIVATE smalab_plot)
# --- end model/plot ---

# --- sensing: tables and saved-model JSON (owner: lead) ---
add_executable(fuzz_sensing fuzz_sensing.c)
target_compile_options(fuzz_sensing PRIVATE -fsanitize=fuzzer)
target_link_options(fuzz_sensing PRIVATE -fsanitize=fuzzer)
target_link_libraries(fuzz_sensing PRIVATE smalab_sensing)
# --- end sensing ---

# --- app: `sensing predict --stream`'s stdin (owner: lead) ---
add_executable(fuzz_stream_input fuzz_stream_input.c ${CMAKE_SOURCE_DIR}/app/stream_input.c)
target_include_directories(fuzz_stream_input PRIVATE ${CMAKE_SOURCE_DIR}/app)
target_compile_options(fuzz_stream_input PRIVATE -fsanitize=fuzzer)
target_link_options(fuzz_stream_input PRIVATE -fsanitize=fuzzer)
target_link_libraries(fuzz_stream_input PRIVATE smalab_sync smalab_core)
# --- end app ---
