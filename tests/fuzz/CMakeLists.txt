# tests/fuzz/: libFuzzer harnesses (VPSIM_FUZZ=ON, clang). Run them with
# tools/fuzz; docs/reliability.md "Fuzzing" has the details and the figures.
if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  message(FATAL_ERROR "VPSIM_FUZZ needs clang (libFuzzer): configure with CC=clang-14 CXX=clang++-14")
endif()
if(NOT VPSIM_SANITIZE)
  message(WARNING "VPSIM_FUZZ without VPSIM_SANITIZE: no AddressSanitizer/UBSan reports, crashes only")
endif()

add_custom_target(fuzzers)

function(vpsim_fuzzer name)
  add_executable(${name} ${name}.cpp ${ARGN})
  target_link_libraries(${name} PRIVATE vpsim_volumes vpsim_scene)
  target_link_options(${name} PRIVATE -fsanitize=fuzzer)
  add_dependencies(fuzzers ${name})
endfunction()

vpsim_fuzzer(fuzz_nifti)
vpsim_fuzzer(fuzz_nrrd)
vpsim_fuzzer(fuzz_raw)
vpsim_fuzzer(fuzz_volume_spec)
vpsim_fuzzer(fuzz_scene toml_impl.cpp)
# The hardware config: parse, round trip, validate, VoxelMemory and the chip
# on a tiny volume (harness_hw.h); toml++ instrumented as for fuzz_scene.
vpsim_fuzzer(fuzz_hw_config toml_impl.cpp)
target_link_libraries(fuzz_hw_config PRIVATE vpsim_golden vpsim_hwmodel)
# `vpsim fps` comparison-set files (harness_fps_set.h); toml++ instrumented.
vpsim_fuzzer(fuzz_fps_set toml_impl.cpp)
target_link_libraries(fuzz_fps_set PRIVATE vpsim_fps_set)
# `vpsim sweep` files (harness_sweep.h); toml++ instrumented.
vpsim_fuzzer(fuzz_sweep toml_impl.cpp)
target_link_libraries(fuzz_sweep PRIVATE vpsim_sweep)
