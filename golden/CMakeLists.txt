# golden/: the scene it defines, the volumes it reads, and the reference renderer.

add_library(vpsim_input STATIC
  input_file.cpp     # the one guarded way a user's file is opened
  stderr_capture.cpp # library chatter on fd 2 captured around a call
)
target_include_directories(vpsim_input PUBLIC $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}> $<INSTALL_INTERFACE:include/vpsim>)

add_library(vpsim_volume STATIC
  volume.cpp         # Volume, conversion rule, spec dispatch, memory limit
  volume_nifti.cpp   # NIfTI-1/2 through niftilib
  volume_nrrd.cpp    # NRRD through Teem
  volume_raw.cpp     # headerless raw (name convention or explicit layout)
  builtin.cpp        # built-in signals
)
target_include_directories(vpsim_volume PUBLIC $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}> $<INSTALL_INTERFACE:include/vpsim>)
target_link_libraries(vpsim_volume PUBLIC vpsim_input PRIVATE vpsim_nifti vpsim_teem ZLIB::ZLIB)

add_library(vpsim_scene STATIC
  scene.cpp          # TOML scene: parse, validate, overrides, resolved output
  toml_text.cpp      # what toml++ may see (a check before every parse)
  toml_reader.cpp    # the one strict TOML reader: key tables, types, overrides
)
target_include_directories(vpsim_scene PUBLIC $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}> $<INSTALL_INTERFACE:include/vpsim>)
target_link_libraries(vpsim_scene PUBLIC vpsim_input tomlplusplus::tomlplusplus)

add_library(vpsim_golden STATIC
  frame.cpp          # the driver: scene + volume -> frame set-up
  transfer.cpp       # transfer-function, preintegration and gradient-modulation tables
  raycaster.cpp      # the golden shear-warp raycaster
  warp.cpp           # base plane -> final image
  ray_template.cpp   # 3D Bresenham ray templates
)
target_include_directories(vpsim_golden PUBLIC $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}> $<INSTALL_INTERFACE:include/vpsim>)
target_link_libraries(vpsim_golden PUBLIC vpsim_volume vpsim_scene PRIVATE glm::glm TBB::tbb)
