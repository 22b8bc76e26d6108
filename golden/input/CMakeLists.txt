# golden/input/: what a user hands vpsim, read safely: the one guarded way a
# file is opened, the one strict TOML reader, and the one-line input errors.
add_library(vpsim_input STATIC
  input_file.cpp     # the one guarded way a user's file is opened
  stderr_capture.cpp # library chatter on fd 2 captured around a call
  toml_text.cpp      # what toml++ may see (a check before every parse)
  toml_reader.cpp    # the one strict TOML reader: key tables, types, overrides
)
vpsim_library_includes(vpsim_input)
target_link_libraries(vpsim_input PUBLIC tomlplusplus::tomlplusplus)
