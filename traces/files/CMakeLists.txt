# traces/files/: how every output file is written: whole or absent (a temporary
# name renamed into place, removed on a signal), and the locked --out folder.
add_library(vpsim_files STATIC
  atomic_file.cpp    # write to a temporary name, rename into place; signal clean-up
  output_dir.cpp     # --out: created, locked for the run, removed if left empty
)
vpsim_library_includes(vpsim_files)
target_link_libraries(vpsim_files PUBLIC vpsim_input)
