# tests/: one gtest binary per area, all run by ctest. Small volumes only.
include(GoogleTest)

function(vpsim_test name)
  add_executable(${name} ${name}.cpp ${ARGN})
  target_link_libraries(${name} PRIVATE vpsim_golden GTest::gtest_main)
  target_compile_definitions(${name} PRIVATE VPSIM_TEST_DATA="${CMAKE_CURRENT_SOURCE_DIR}/data"
                                             VPSIM_BINARY="$<TARGET_FILE:vpsim>")
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60)
endfunction()

vpsim_test(volume_test)
target_link_libraries(volume_test PRIVATE vpsim_nifti vpsim_teem)
vpsim_test(scene_test)
vpsim_test(arith_test)
vpsim_test(frame_test)
vpsim_test(ray_template_test)
vpsim_test(golden_closed_form_test)
vpsim_test(golden_reference_test reference/image_order.cpp)
vpsim_test(cli_test)
target_link_libraries(cli_test PRIVATE vpsim_outputs)
add_dependencies(cli_test vpsim)
vpsim_test(sim_test)
target_link_libraries(sim_test PRIVATE vpsim_sim)
