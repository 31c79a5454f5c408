# pfs_service: everything that turns the outside world (DDS, YAML, files, signals, time) into
# core calls. Executables: the daemon pfsd and the command-line tool pfs.
find_package(yaml-cpp REQUIRED)
find_package(CLI11 REQUIRED)
find_package(spdlog REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(SYSTEMD REQUIRED IMPORTED_TARGET libsystemd)
pkg_check_modules(ZSTD REQUIRED IMPORTED_TARGET libzstd)  # MCAP chunk compression
pfs_find_opencv_module(imgcodecs)
find_package(BZip2 REQUIRED)  # compressed recordings (CARMEN .clf.bz2)
find_package(ZLIB REQUIRED)   # compressed recordings (.gz)

file(GLOB_RECURSE PFS_SERVICE_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
add_library(pfs_service STATIC ${PFS_SERVICE_SOURCES})
target_include_directories(pfs_service PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(pfs_service PUBLIC pfs_core pfs_msgs yaml-cpp CLI11::CLI11 spdlog::spdlog
                                         opencv_imgcodecs PkgConfig::SYSTEMD PkgConfig::ZSTD BZip2::BZip2
                                         ZLIB::ZLIB pthread)
target_compile_definitions(pfs_service PUBLIC
  PFS_VERSION="${PROJECT_VERSION}"
  PFS_INSTALL_DATADIR="${CMAKE_INSTALL_FULL_DATADIR}/pfsd"
  PFS_SOURCE_CONFIG_DIR="${PROJECT_SOURCE_DIR}/config")
pfs_project_target(pfs_service)

add_executable(pfsd app/pfsd_main.cpp)
target_link_libraries(pfsd PRIVATE pfs_service)
pfs_project_target(pfsd)

add_executable(pfs app/pfs_main.cpp)
target_link_libraries(pfs PRIVATE pfs_service)
pfs_project_target(pfs)

install(TARGETS pfsd pfs RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
