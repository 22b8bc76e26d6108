# golden/frame/: the host's side of a frame, the same for every machine: the
# driver's set-up (scene + volume -> factorisation, planes, tables) and the warp
# of a base plane to the final image.
add_library(vpsim_frame STATIC
  frame.cpp          # the driver: scene + volume -> frame set-up
  warp.cpp           # base plane -> final image
)
vpsim_library_includes(vpsim_frame)
target_link_libraries(vpsim_frame PUBLIC vpsim_volumes vpsim_scene vpsim_arith)
