# `cmake --install`: the CLI, ukfpano::core (header-only), ukfpano::filter and ukfpano::render
# (headers, static libraries), the SPIR-V modules, the shipped parameters and a CMake package:
#   find_package(ukfpano CONFIG REQUIRED)
#   target_link_libraries(app PRIVATE ukfpano::filter ukfpano::render)
include(GNUInstallDirs)
include(CMakePackageConfigHelpers)

set_target_properties(ukfpano_core PROPERTIES EXPORT_NAME core)
set_target_properties(ukfpano_filter PROPERTIES EXPORT_NAME filter)
set_target_properties(ukfpano_render PROPERTIES EXPORT_NAME render)
install(TARGETS ukfpano_core ukfpano_filter ukfpano_render EXPORT ukfpanoTargets
  ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
  LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
  INCLUDES DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(DIRECTORY core/include/ukfpano filter/include/ukfpano render/include/ukfpano
  ${PROJECT_BINARY_DIR}/filter/include/ukfpano  # the shipped parameters, generated
  DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})

set(UKFPANO_INSTALL_DATADIR ${CMAKE_INSTALL_DATADIR}/ukfpano)
install(FILES ${UKFPANO_SPIRV_MODULES} DESTINATION ${UKFPANO_INSTALL_DATADIR}/shaders)
install(FILES data/calibration.json data/filter_params.json DESTINATION ${UKFPANO_INSTALL_DATADIR})
install(FILES docs/shader-interface.md DESTINATION ${CMAKE_INSTALL_DOCDIR})

set(UKFPANO_CMAKE_DIR ${CMAKE_INSTALL_LIBDIR}/cmake/ukfpano)
install(EXPORT ukfpanoTargets NAMESPACE ukfpano:: DESTINATION ${UKFPANO_CMAKE_DIR})
configure_package_config_file(cmake/ukfpanoConfig.cmake.in
  ${CMAKE_CURRENT_BINARY_DIR}/ukfpanoConfig.cmake
  INSTALL_DESTINATION ${UKFPANO_CMAKE_DIR}
  PATH_VARS UKFPANO_INSTALL_DATADIR)
write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/ukfpanoConfigVersion.cmake
  COMPATIBILITY SameMinorVersion)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/ukfpanoConfig.cmake
  ${CMAKE_CURRENT_BINARY_DIR}/ukfpanoConfigVersion.cmake
  DESTINATION ${UKFPANO_CMAKE_DIR})
