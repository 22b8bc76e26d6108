# hwmodel/: the modelled hardware, one file or folder per unit (docs/architecture.md).
add_library(vpsim_hwmodel STATIC
  voxel_memory/sdram_config.cpp   # SdramConfig: parameters, defaults, validation, layout names
  voxel_memory/voxel_mapper.cpp   # VoxelMapper: voxel <-> burst <-> (module, bank, row, column)
  voxel_memory/voxel_memory.cpp   # VoxelMemory: SDRAM controllers, timing, back-pressure, stats
  sections.cpp                    # sectioning: strips of the sample grid, in processing order
  slice_memory.cpp                # slice memories and the loader (address generator, de-skew)
  pipelines.cpp                   # interpolation, gradient and shading stages, P lanes each
  compositor.cpp                  # compositing buffer and base-plane memory
  chip.cpp                        # the chip: units, FIFOs, the clock loop, stats
  chip_probes.cpp                 # what traces see: signals, units, buffers (built only when traced)
  cycle_bound.cpp                 # the frame's cycles in closed form (the yardstick, trace size estimates)
  hw_config.cpp                   # HwConfig from TOML presets and overrides, and back; its validation
  preset_dir.cpp                  # where the presets are: installed, build tree, or $VPSIM_PRESET_DIR
)
vpsim_library_includes(vpsim_hwmodel)
target_link_libraries(vpsim_hwmodel PUBLIC vpsim_sim vpsim_frame PRIVATE tomlplusplus::tomlplusplus)
set_source_files_properties(preset_dir.cpp PROPERTIES
                            COMPILE_DEFINITIONS VPSIM_SOURCE_PRESET_DIR="${CMAKE_CURRENT_SOURCE_DIR}/presets")
