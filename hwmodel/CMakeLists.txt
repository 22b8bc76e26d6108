# hwmodel/: the modelled hardware (docs/architecture.md). Shared by every
# machine: the configuration and its presets, the voxel memory. Each machine's
# units live in a room of their own: object_order/ (VolumePro-style).
add_library(vpsim_hwmodel STATIC
  voxel_memory/sdram_config.cpp   # SdramConfig: parameters, defaults, validation, layout names
  voxel_memory/voxel_mapper.cpp   # VoxelMapper: voxel <-> burst <-> (module, bank, row, column)
  voxel_memory/voxel_memory.cpp   # VoxelMemory: SDRAM controllers, timing, back-pressure, stats
  hw_config.cpp                   # HwConfig from TOML presets and overrides, and back; its validation
  preset_dir.cpp                  # where the presets are: installed, build tree, or $VPSIM_PRESET_DIR
  machine.cpp                     # the machines by architecture name
  chip.cpp                        # simulate(): the config's machine, timed
  chip_probes.cpp                 # ChipProbes: what traces see of any machine
  voxel_memory/voxel_memory_probes.cpp  # what traces see of the voxel memory
  object_order/sections.cpp       # sectioning: strips of the sample grid, in processing order
  object_order/slice_memory.cpp   # slice memories and the loader (address generator, de-skew)
  object_order/interpolation.cpp  # interpolation module: sequencer, lerp in i, lerp in j and k
  object_order/gradient.cpp       # gradient module: central differences over beam FIFOs and the ring
  object_order/shading.cpp        # classification/shading module: LUT, modulation, Phong, crop/clip
  object_order/compositing.cpp    # compositing buffer, section memory and base-plane memory
  object_order/chip.cpp           # the chip: its units in data-flow order, the tick order, the machine
  object_order/cycle_bound.cpp    # the frame's cycles in closed form (the yardstick, trace size estimates)
)
vpsim_library_includes(vpsim_hwmodel)
target_link_libraries(vpsim_hwmodel PUBLIC vpsim_sim vpsim_frame PRIVATE tomlplusplus::tomlplusplus)
set_source_files_properties(preset_dir.cpp PROPERTIES
                            COMPILE_DEFINITIONS VPSIM_SOURCE_PRESET_DIR="${CMAKE_CURRENT_SOURCE_DIR}/presets")
