# Every dependency is a Debian package (tools/setup installs them).
find_package(glm CONFIG REQUIRED)
find_package(OpenImageIO CONFIG REQUIRED)
include(${CMAKE_CURRENT_LIST_DIR}/OiioQuirk.cmake)
find_package(GTest REQUIRED)
find_package(benchmark REQUIRED)
find_package(CLI11 CONFIG REQUIRED)
find_package(tomlplusplus CONFIG REQUIRED)
find_package(nlohmann_json CONFIG REQUIRED)
find_package(TBB CONFIG REQUIRED)
find_package(ZLIB REQUIRED)

# Quirk B: NIfTI's CMake config points at the wrong directory; import by hand.
find_path(NIFTI_INCLUDE_DIR nifti1_io.h PATH_SUFFIXES nifti REQUIRED)
find_library(NIFTI_IO_LIB niftiio REQUIRED)
find_library(NIFTI2_LIB nifti2 REQUIRED)
find_library(ZNZ_LIB znz REQUIRED)
add_library(vpsim_nifti INTERFACE)
target_include_directories(vpsim_nifti SYSTEM INTERFACE ${NIFTI_INCLUDE_DIR})
target_link_libraries(vpsim_nifti INTERFACE ${NIFTI2_LIB} ${NIFTI_IO_LIB} ${ZNZ_LIB} ZLIB::ZLIB m)

# Quirk C: Teem's exported target points at Debian's build tree.
find_path(TEEM_INCLUDE_DIR teem/nrrd.h REQUIRED)
find_library(TEEM_LIB teem PATHS /usr/lib REQUIRED)
add_library(vpsim_teem INTERFACE)
target_include_directories(vpsim_teem SYSTEM INTERFACE ${TEEM_INCLUDE_DIR})
target_link_libraries(vpsim_teem INTERFACE ${TEEM_LIB})

# The Python module (tools/python) and the Python tests: Debian's python3 by
# default (a python3 earlier on PATH, e.g. pyenv's, would build a module
# Debian's cannot import, and lack Debian's numpy and matplotlib;
# -DPython3_EXECUTABLE=... picks another) and Debian's pybind11-dev.
option(VPSIM_PYTHON "Build the vpsim Python module (tools/python)" ON)
set(VPSIM_PYTHON_MODULE OFF)
# Not in a sanitizer build: Debian's python3 cannot load a module built with
# ASan/UBSan (their runtime must come first); the normal build tests it.
if(VPSIM_SANITIZE)
  message(STATUS "vpsim: no Python module in a sanitizer build (the normal build has it)")
elseif(VPSIM_PYTHON)
  if(NOT DEFINED Python3_EXECUTABLE AND EXISTS /usr/bin/python3)
    set(Python3_EXECUTABLE /usr/bin/python3)
  endif()
  find_package(Python3 COMPONENTS Interpreter Development.Module)
  find_package(pybind11 CONFIG)
  if(Python3_FOUND AND pybind11_FOUND)
    set(VPSIM_PYTHON_MODULE ON)
  else()
    message(STATUS "vpsim: no Python module (needs python3-dev and pybind11-dev; tools/setup installs them)")
  endif()
endif()
