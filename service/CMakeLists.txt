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
# The IDL texts, embedded for self-describing MCAP recordings (schema encoding "ros2idl").
file(GLOB_RECURSE PFS_IDL_TEXT_FILES CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/idl/*.idl)
set(PFS_IDL_TEXTS_CPP ${CMAKE_CURRENT_BINARY_DIR}/gen/idl_texts_data.cpp)
add_custom_command(
  OUTPUT ${PFS_IDL_TEXTS_CPP}
  COMMAND ${CMAKE_COMMAND} -DIDL_DIR=${PROJECT_SOURCE_DIR}/idl -DOUTPUT=${PFS_IDL_TEXTS_CPP}
          -P ${PROJECT_SOURCE_DIR}/cmake/embed_idl.cmake
  DEPENDS ${PFS_IDL_TEXT_FILES} ${PROJECT_SOURCE_DIR}/cmake/embed_idl.cmake
  COMMENT "embedding idl/*.idl"
  VERBATIM)
add_library(pfs_service STATIC ${PFS_SERVICE_SOURCES} ${PFS_IDL_TEXTS_CPP})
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
