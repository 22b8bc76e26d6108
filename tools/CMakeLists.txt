# tools/: the vpsim command and scripts.
# The comparison-set reader apart, so that tests/fuzz can fuzz it.
add_library(vpsim_fps_set STATIC fps_set.cpp)
target_include_directories(vpsim_fps_set PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(vpsim_fps_set PUBLIC vpsim_volumes vpsim_scene PRIVATE vpsim_hwmodel)

# `vpsim sweep` (docs/design-space.md): the sweep file, its points, the workers, the table.
add_library(vpsim_sweep STATIC sweep/sweep_file.cpp sweep/sweep_point.cpp sweep/sweep_table.cpp sweep/pareto.cpp sweep/worker_pool.cpp
                               sweep/sweep_command.cpp)
target_include_directories(vpsim_sweep PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(vpsim_sweep PUBLIC vpsim_scene vpsim_hwmodel vpsim_volumes nlohmann_json::nlohmann_json
                      PRIVATE vpsim_frame vpsim_golden vpsim_images vpsim_files vpsim_summaries CLI11::CLI11)

add_executable(vpsim vpsim.cpp fps.cpp)
target_link_libraries(vpsim PRIVATE vpsim_golden vpsim_hwmodel vpsim_traces vpsim_images vpsim_fps_set vpsim_sweep CLI11::CLI11)

add_executable(golden_bench bench/golden_bench.cpp)
target_link_libraries(golden_bench PRIVATE vpsim_golden benchmark::benchmark)

add_executable(sim_bench bench/sim_bench.cpp)
target_link_libraries(sim_bench PRIVATE vpsim_sim benchmark::benchmark)

add_executable(chip_bench bench/chip_bench.cpp)
target_link_libraries(chip_bench PRIVATE vpsim_hwmodel benchmark::benchmark)

add_executable(chip_once bench/chip_once.cpp)
target_link_libraries(chip_once PRIVATE vpsim_golden vpsim_hwmodel)


# The Python module (tools/python), when cmake/Dependencies.cmake found
# Python and pybind11.
if(VPSIM_PYTHON_MODULE)
  add_subdirectory(python)
endif()
