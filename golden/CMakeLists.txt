# golden/: the golden raycaster, and in rooms of their own what it shares with
# the hardware model: input (files, TOML, errors), volumes, scene, arith (the
# shared arithmetic) and frame (the driver's set-up and the warp).
add_subdirectory(input)
add_subdirectory(volumes)
add_subdirectory(scene)
add_subdirectory(arith)
add_subdirectory(frame)

add_library(vpsim_golden STATIC
  raycaster.cpp      # the golden shear-warp raycaster
  ray_template.cpp   # 3D Bresenham ray templates
)
vpsim_library_includes(vpsim_golden)
target_link_libraries(vpsim_golden PUBLIC vpsim_frame PRIVATE glm::glm TBB::tbb)
