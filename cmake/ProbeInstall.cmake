# install() rules and an exported CMake package: another project does
#   find_package(probe 0.1 REQUIRED)
#   target_link_libraries(app PRIVATE probe::probe)
include(GNUInstallDirs)
include(CMakePackageConfigHelpers)

set(PROBE_CMAKE_DIR "${CMAKE_INSTALL_LIBDIR}/cmake/probe")

install(TARGETS probe EXPORT probeTargets
  ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
  LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
  RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR}
  INCLUDES DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(DIRECTORY libprobe/include/probe DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(FILES "${PROJECT_BINARY_DIR}/generated/probe/version.h"
  DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/probe)
install(TARGETS probe_cli RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
# The OpenImageIO module the library opens for formats other than OpenEXR (oiio_module.h).
install(TARGETS probe_oiio EXPORT probeTargets LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}/probe)

install(EXPORT probeTargets NAMESPACE probe:: DESTINATION ${PROBE_CMAKE_DIR})
configure_package_config_file(cmake/probeConfig.cmake.in
  "${PROJECT_BINARY_DIR}/probeConfig.cmake"
  INSTALL_DESTINATION ${PROBE_CMAKE_DIR})
write_basic_package_version_file("${PROJECT_BINARY_DIR}/probeConfigVersion.cmake"
  COMPATIBILITY SameMinorVersion)
install(FILES "${PROJECT_BINARY_DIR}/probeConfig.cmake" "${PROJECT_BINARY_DIR}/probeConfigVersion.cmake"
  DESTINATION ${PROBE_CMAKE_DIR})
