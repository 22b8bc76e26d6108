# traces/images/: images in and out through OpenImageIO, and their comparison.
add_library(vpsim_images STATIC
  image_io.cpp       # the one file that includes OpenImageIO
  image_quality.cpp  # error in 8-bit steps and PSNR against a reference
)
vpsim_library_includes(vpsim_images)
target_link_libraries(vpsim_images PUBLIC vpsim_frame PRIVATE vpsim_files OpenImageIO::OpenImageIO)
