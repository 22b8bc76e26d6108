# tests/: one gtest binary per area, all run by ctest. Small volumes only.
include(GoogleTest)

function(vpsim_test name)
  add_executable(${name} ${name}.cpp ${ARGN})
  target_link_libraries(${name} PRIVATE vpsim_golden GTest::gtest_main)
  target_compile_definitions(${name} PRIVATE VPSIM_TESTS_DIR="${CMAKE_CURRENT_SOURCE_DIR}"
                                             VPSIM_BINARY="$<TARGET_FILE:vpsim>")
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60)
endfunction()

vpsim_test(volume_test)
target_link_libraries(volume_test PRIVATE vpsim_nifti vpsim_teem)
vpsim_test(scene_test)
vpsim_test(toml_reader_test)
target_link_libraries(toml_reader_test PRIVATE vpsim_hwmodel vpsim_fps_set)
vpsim_test(arith_test)
vpsim_test(frame_test)
vpsim_test(ray_template_test)
vpsim_test(golden_closed_form_test)
vpsim_test(arith_closed_form_test)
vpsim_test(golden_samples_test reference/image_order.cpp)
vpsim_test(golden_reference_test reference/image_order.cpp)
vpsim_test(cli_test)
target_link_libraries(cli_test PRIVATE vpsim_traces vpsim_images)
add_dependencies(cli_test vpsim)
vpsim_test(sim_test)
target_link_libraries(sim_test PRIVATE vpsim_sim)
vpsim_test(fuzz_regression_test)
target_link_libraries(fuzz_regression_test PRIVATE vpsim_hwmodel)
vpsim_test(determinism_test)
target_link_libraries(determinism_test PRIVATE nlohmann_json::nlohmann_json)
add_dependencies(determinism_test vpsim)
vpsim_test(limits_test)
target_link_libraries(limits_test PRIVATE vpsim_nifti)
add_dependencies(limits_test vpsim)
vpsim_test(golden_modes_test reference/image_order.cpp)
vpsim_test(voxel_memory_test)
target_link_libraries(voxel_memory_test PRIVATE vpsim_hwmodel)
vpsim_test(hwmodel_test)
vpsim_test(fixed_formats_test)
target_link_libraries(fixed_formats_test PRIVATE vpsim_hwmodel vpsim_images)
target_link_libraries(hwmodel_test PRIVATE vpsim_hwmodel)
vpsim_test(run_command_test)
target_link_libraries(run_command_test PRIVATE nlohmann_json::nlohmann_json)
add_dependencies(run_command_test vpsim)
vpsim_test(sectioning_test)
target_link_libraries(sectioning_test PRIVATE vpsim_hwmodel)
vpsim_test(fps_command_test)
target_link_libraries(fps_command_test PRIVATE nlohmann_json::nlohmann_json)
add_dependencies(fps_command_test vpsim)
vpsim_test(traces_test)
target_link_libraries(traces_test PRIVATE vpsim_hwmodel vpsim_traces vpsim_images nlohmann_json::nlohmann_json)
add_dependencies(traces_test vpsim)
vpsim_test(trace_names_test)
target_link_libraries(trace_names_test PRIVATE vpsim_hwmodel vpsim_traces vpsim_images nlohmann_json::nlohmann_json)
vpsim_test(outputs_test)
add_dependencies(outputs_test vpsim)
vpsim_test(sweep_test)
target_link_libraries(sweep_test PRIVATE vpsim_sweep)
vpsim_test(sweep_pareto_test)
target_link_libraries(sweep_pareto_test PRIVATE vpsim_sweep)
vpsim_test(sweep_command_test)
target_link_libraries(sweep_command_test PRIVATE nlohmann_json::nlohmann_json)
add_dependencies(sweep_command_test vpsim)
# vpsim sweep beyond one machine: 3 shards through GNU parallel (Debian's
# parallel, tools/setup) and --list | parallel, merged into the unsharded table.
add_test(NAME sweep_parallel_shards
         COMMAND python3 ${CMAKE_CURRENT_SOURCE_DIR}/sweep/parallel_shards.py --vpsim $<TARGET_FILE:vpsim>
                 ${CMAKE_CURRENT_SOURCE_DIR}/sweep/shards.toml)
# docs/sweeps/smoke.toml runs, every point with a result and none failed.
add_test(NAME sweep_smoke
         COMMAND sh -c "rm -rf \"$0\" && \"$1\" sweep \"$2\" --out \"$0\" && test $(wc -l < \"$0/results.csv\") -eq 9 && ! grep -q ',failed,' \"$0/results.csv\""
                 ${CMAKE_CURRENT_BINARY_DIR}/sweep_smoke $<TARGET_FILE:vpsim> ${PROJECT_SOURCE_DIR}/docs/sweeps/smoke.toml)

# A second parser of the timeline, independent of traces_test's: written from
# the Trace Event Format specification, Python stdlib only (Debian 12 packages
# none); it checks timelines of small runs and refuses broken copies of one.
add_test(NAME timeline_trace_events
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/timeline/check_trace_events.py --vpsim $<TARGET_FILE:vpsim>)

# Random whole runs of `vpsim run --check` with every trace on (tools/random_runs,
# docs/reliability.md): a fixed seed, so the same runs every time.
add_test(NAME random_runs COMMAND ${PROJECT_SOURCE_DIR}/tools/random_runs --runs 20 --seed 1
                                  --vpsim $<TARGET_FILE:vpsim>)
set_tests_properties(random_runs PROPERTIES TIMEOUT 900)

# The input side of docs/reliability.md: guarded files, memory, quoting, chatter.
vpsim_test(inputs_test)
target_link_libraries(inputs_test PRIVATE vpsim_hwmodel vpsim_traces vpsim_images vpsim_fps_set vpsim_nifti ZLIB::ZLIB)
add_dependencies(inputs_test vpsim)

# The mutation list of tools/mutate still matches the sources (each mutation's
# text found exactly once); the mutation run itself is docs/reliability.md's.
add_test(NAME mutation_list COMMAND ${PROJECT_SOURCE_DIR}/tools/mutate --check)

# The product stands alone: nothing in the tree cites the developers' shared folder
# (docs/sources.md holds what vpsim takes from the published record).
# tools/plot_sweep draws the smoke sweep's table (fps against SRAM and SDRAM
# bandwidth, its Pareto front marked) into a PNG.
add_test(NAME plot_sweep
         COMMAND sh -c "rm -rf \"$0\" && \"$1\" sweep \"$2\" --out \"$0\" && \"$3\" \"$0\" --out \"$0/sweep.png\" && test -s \"$0/sweep.png\""
                 ${CMAKE_CURRENT_BINARY_DIR}/plot_sweep $<TARGET_FILE:vpsim> ${PROJECT_SOURCE_DIR}/docs/sweeps/smoke.toml
                 ${PROJECT_SOURCE_DIR}/tools/plot_sweep)
set_tests_properties(plot_sweep PROPERTIES ENVIRONMENT MPLBACKEND=Agg)
# The Python module against the vpsim command, and the example that sweeps from Python.
if(VPSIM_PYTHON_MODULE)
  add_test(NAME python_module
           COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/python/module_test.py --vpsim $<TARGET_FILE:vpsim>
                   --work ${CMAKE_CURRENT_BINARY_DIR}/python_module)
  add_test(NAME python_sweep_example
           COMMAND ${Python3_EXECUTABLE} ${PROJECT_SOURCE_DIR}/docs/examples/sweep_from_python.py --size 16
                   --vpsim $<TARGET_FILE:vpsim> --out ${CMAKE_CURRENT_BINARY_DIR}/python_sweep_example)
  set_tests_properties(python_module python_sweep_example PROPERTIES
                       ENVIRONMENT "PYTHONPATH=${PROJECT_BINARY_DIR}/python;MPLBACKEND=Agg")
  set_tests_properties(python_sweep_example PROPERTIES
                       PASS_REGULAR_EXPRESSION "sweep_from_python: 9 points, [1-9] on the front")
endif()

# docs/architecture.md's picture of the rooms' links is the CMakeLists'.
add_test(NAME architecture_links
         COMMAND python3 ${CMAKE_CURRENT_SOURCE_DIR}/architecture/check_links.py ${PROJECT_SOURCE_DIR})

add_test(NAME stands_alone
         COMMAND sh -c "! grep -rIn --exclude-dir=.git --exclude-dir='build*' --exclude-dir=out -E '\\.\\./shared/(reference|seeds|peers|hooks)' ."
         WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})

# Every figure README.md and docs/ quote from the model is what the model gives now
# (tools/figures, docs/figures.toml). Cycles do not depend on the build, so the
# sanitizer build, where the 256³ runs are slow, leaves it out.
if(NOT VPSIM_SANITIZE)
  add_test(NAME figures COMMAND ${PROJECT_SOURCE_DIR}/tools/figures --check --skip-heavy --jobs 2
                                --vpsim $<TARGET_FILE:vpsim>)
  set_tests_properties(figures PROPERTIES TIMEOUT 900)
  # cmake --install into a scratch prefix, moved; presets found relative to the
  # executable; find_package(vpsim) from a consumer project (tests/install/).
  add_test(NAME install COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/install/check_install ${PROJECT_BINARY_DIR})
  set_tests_properties(install PROPERTIES TIMEOUT 600)
endif()
