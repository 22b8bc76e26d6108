# golden/scene/: the scene file (docs/scene.md): its keys, defaults, checks and write-back.
add_library(vpsim_scene STATIC
  scene.cpp          # TOML scene: parse, validate, overrides, resolved output
)
vpsim_library_includes(vpsim_scene)
target_link_libraries(vpsim_scene PUBLIC vpsim_input)
