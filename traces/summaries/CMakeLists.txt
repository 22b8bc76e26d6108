# traces/summaries/: the JSON summaries of a run (summary.json, stats.json).
add_library(vpsim_summaries STATIC
  summary.cpp        # JSON summaries
  run_summary.cpp    # stats.json of a hardware simulation
)
vpsim_library_includes(vpsim_summaries)
target_compile_definitions(vpsim_summaries PRIVATE VPSIM_VERSION="${PROJECT_VERSION}")
target_link_libraries(vpsim_summaries PUBLIC vpsim_golden vpsim_hwmodel vpsim_images PRIVATE nlohmann_json::nlohmann_json)
