# traces/: the traces of a hardware run (waveforms, timeline, per-plane series)
# and, in rooms of their own, the files, images and summaries every command writes.
add_subdirectory(files)
add_subdirectory(images)
add_subdirectory(summaries)

add_library(vpsim_traces STATIC
  vcd_writer.cpp       # VCD waveforms of the chip's probes
  timeline_writer.cpp  # Perfetto / Chrome trace-event timeline
  slice_csv.cpp        # per-plane time series
  trace_set.cpp        # the traces a run switches on: options, the chip observer
)
vpsim_library_includes(vpsim_traces)
target_link_libraries(vpsim_traces PUBLIC vpsim_hwmodel vpsim_files vpsim_summaries PRIVATE nlohmann_json::nlohmann_json)
