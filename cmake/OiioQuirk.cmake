# Quirk A: OIIO's exported target lists /usr/include/opencv4, which does not
# exist without libopencv-dev and breaks the generate step. Used by the build
# (Dependencies.cmake) and by an installed vpsim's package config.
get_target_property(_oiio_inc OpenImageIO::OpenImageIO INTERFACE_INCLUDE_DIRECTORIES)
if(_oiio_inc)
  list(FILTER _oiio_inc EXCLUDE REGEX "opencv4")
  set_target_properties(OpenImageIO::OpenImageIO PROPERTIES INTERFACE_INCLUDE_DIRECTORIES "${_oiio_inc}")
endif()
