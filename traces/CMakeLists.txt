# traces/: writers of every output file (images, summaries, traces).
add_library(vpsim_outputs STATIC
  atomic_file.cpp    # write to a temporary name, rename into place
  output_dir.cpp     # --out: created, locked for the run, removed if left empty
  image_io.cpp       # the one file that includes OpenImageIO
  summary.cpp        # JSON summaries
  run_summary.cpp    # stats.json of a hardware simulation
  vcd_writer.cpp     # VCD waveforms of the chip's probes
  timeline_writer.cpp  # Perfetto / Chrome trace-event timeline
  slice_csv.cpp      # per-plane time series
  trace_set.cpp      # the traces a run switches on: options, the chip observer
)
target_include_directories(vpsim_outputs PUBLIC $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}> $<INSTALL_INTERFACE:include/vpsim>)
target_compile_definitions(vpsim_outputs PRIVATE VPSIM_VERSION="${PROJECT_VERSION}")
target_link_libraries(vpsim_outputs PUBLIC vpsim_golden vpsim_hwmodel PRIVATE OpenImageIO::OpenImageIO nlohmann_json::nlohmann_json)
