# cmake --install: the vpsim command, the presets it finds relative to itself
# (hwmodel/preset_dir.h), the docs, and the libraries with their headers as an
# exported package (find_package(vpsim) -> vpsim::golden, vpsim::hwmodel, ...).
include(GNUInstallDirs)
include(CMakePackageConfigHelpers)

set(_libs vpsim_sim vpsim_input vpsim_volumes vpsim_scene vpsim_arith vpsim_frame vpsim_golden vpsim_hwmodel
          vpsim_files vpsim_images vpsim_summaries vpsim_traces vpsim_nifti vpsim_teem)
foreach(_lib IN LISTS _libs)
  string(REPLACE "vpsim_" "" _name ${_lib})
  set_target_properties(${_lib} PROPERTIES EXPORT_NAME ${_name})
endforeach()

install(TARGETS vpsim RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(TARGETS ${_libs} EXPORT vpsimTargets ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR})
foreach(_dir sim golden hwmodel traces)
  install(DIRECTORY ${PROJECT_SOURCE_DIR}/${_dir}/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/vpsim/${_dir}
          FILES_MATCHING PATTERN "*.h")
endforeach()
install(DIRECTORY ${PROJECT_SOURCE_DIR}/hwmodel/presets/ DESTINATION ${CMAKE_INSTALL_DATADIR}/vpsim/presets)
install(DIRECTORY ${PROJECT_SOURCE_DIR}/docs/ DESTINATION ${CMAKE_INSTALL_DOCDIR})
install(FILES ${PROJECT_SOURCE_DIR}/README.md DESTINATION ${CMAKE_INSTALL_DOCDIR})

set(_cmake_dir ${CMAKE_INSTALL_LIBDIR}/cmake/vpsim)
install(EXPORT vpsimTargets NAMESPACE vpsim:: DESTINATION ${_cmake_dir})
configure_package_config_file(${CMAKE_CURRENT_LIST_DIR}/vpsimConfig.cmake.in
                              ${PROJECT_BINARY_DIR}/vpsimConfig.cmake INSTALL_DESTINATION ${_cmake_dir})
write_basic_package_version_file(${PROJECT_BINARY_DIR}/vpsimConfigVersion.cmake COMPATIBILITY SameMinorVersion)
install(FILES ${PROJECT_BINARY_DIR}/vpsimConfig.cmake ${PROJECT_BINARY_DIR}/vpsimConfigVersion.cmake
              ${CMAKE_CURRENT_LIST_DIR}/OiioQuirk.cmake DESTINATION ${_cmake_dir})
