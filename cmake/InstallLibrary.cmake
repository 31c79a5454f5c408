# The consumer library (core/CMakeLists.txt: pfs_map) with its headers and a CMake package, so
# another project's `find_package(pfs 0.1)` and `target_link_libraries(x PRIVATE pfs::map)` work
# against the installed tree. Component `pfs_dev`, so it installs alone:
#   cmake --install build --prefix /some/where --component pfs_dev
# tests/install checks that an outside project (examples/acc_consumer) builds against it.
include(CMakePackageConfigHelpers)
set(pfs_cmake_dest ${CMAKE_INSTALL_LIBDIR}/cmake/pfs)
install(TARGETS pfs_map EXPORT pfsTargets COMPONENT pfs_dev
        ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
        INCLUDES DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(FILES ${PFS_MAP_HEADERS} DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/pfs COMPONENT pfs_dev)
install(EXPORT pfsTargets NAMESPACE pfs:: DESTINATION ${pfs_cmake_dest} COMPONENT pfs_dev)
configure_package_config_file(${PROJECT_SOURCE_DIR}/cmake/pfsConfig.cmake.in
                              ${PROJECT_BINARY_DIR}/pfsConfig.cmake
                              INSTALL_DESTINATION ${pfs_cmake_dest})
write_basic_package_version_file(${PROJECT_BINARY_DIR}/pfsConfigVersion.cmake
                                 VERSION ${PROJECT_VERSION} COMPATIBILITY SameMinorVersion)
install(FILES ${PROJECT_BINARY_DIR}/pfsConfig.cmake ${PROJECT_BINARY_DIR}/pfsConfigVersion.cmake
        DESTINATION ${pfs_cmake_dest} COMPONENT pfs_dev)
