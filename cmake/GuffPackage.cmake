# The installed SDK: `cmake --install` writes the public headers (install(DIRECTORY) rules beside
# each layer), the static libraries of the export set guffTargets (install(TARGETS) rules beside
# each target), the guff and guffd binaries, and here the package files that make
# find_package(guff CONFIG) work:
#   <libdir>/cmake/guff/guffConfig.cmake         finds the dependencies, includes the targets
#   <libdir>/cmake/guff/guffConfigVersion.cmake  0.x: same minor version is compatible
#   <libdir>/cmake/guff/guffTargets.cmake        guff::base ... guff::client (imported, static)
# tests/consumer builds a project against an installed copy (ctest: sdk_consumer).
include(CMakePackageConfigHelpers)

set(GUFF_INSTALL_CMAKEDIR ${CMAKE_INSTALL_LIBDIR}/cmake/guff)
set(GUFF_INSTALL_PROTODIR ${CMAKE_INSTALL_DATADIR}/guff/proto)

install(EXPORT guffTargets NAMESPACE guff:: FILE guffTargets.cmake DESTINATION ${GUFF_INSTALL_CMAKEDIR})
configure_package_config_file(${CMAKE_CURRENT_LIST_DIR}/guffConfig.cmake.in
  ${CMAKE_CURRENT_BINARY_DIR}/guffConfig.cmake
  INSTALL_DESTINATION ${GUFF_INSTALL_CMAKEDIR}
  PATH_VARS CMAKE_INSTALL_INCLUDEDIR GUFF_INSTALL_PROTODIR)
write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/guffConfigVersion.cmake
  VERSION ${PROJECT_VERSION} COMPATIBILITY SameMinorVersion)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/guffConfig.cmake ${CMAKE_CURRENT_BINARY_DIR}/guffConfigVersion.cmake
  DESTINATION ${GUFF_INSTALL_CMAKEDIR})
