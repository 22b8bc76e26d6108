# golden/volumes/: Volume, its readers (NIfTI, NRRD, raw) and the built-in signals.
add_library(vpsim_volumes STATIC
  volume.cpp         # Volume, conversion rule, spec dispatch, memory limit
  volume_nifti.cpp   # NIfTI-1/2 through niftilib
  volume_nrrd.cpp    # NRRD through Teem
  volume_raw.cpp     # headerless raw (name convention or explicit layout)
  builtin.cpp        # built-in signals
)
vpsim_library_includes(vpsim_volumes)
target_link_libraries(vpsim_volumes PUBLIC vpsim_input PRIVATE vpsim_nifti vpsim_teem ZLIB::ZLIB)
