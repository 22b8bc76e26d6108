# tools/python: the `vpsim` Python module (pybind11; README "Python"), built
# as build/python/vpsim*.so for the Python found by tools/CMakeLists.txt.
pybind11_add_module(vpsim_python MODULE NO_EXTRAS module.cpp toml_from_python.cpp)  # NO_EXTRAS: no LTO, as the libraries
set_target_properties(vpsim_python PROPERTIES OUTPUT_NAME vpsim LIBRARY_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/python)
target_include_directories(vpsim_python PRIVATE ${PROJECT_SOURCE_DIR})
target_link_libraries(vpsim_python PRIVATE vpsim_golden vpsim_hwmodel vpsim_summaries)
# P/lib/pythonX.Y/dist-packages: on the path of Debian's python3 for P = /usr/local.
set(VPSIM_PYTHON_INSTALL_DIR lib/python${Python3_VERSION_MAJOR}.${Python3_VERSION_MINOR}/dist-packages CACHE STRING
    "Where cmake --install puts the vpsim Python module (relative to the prefix)")
install(TARGETS vpsim_python LIBRARY DESTINATION ${VPSIM_PYTHON_INSTALL_DIR})
