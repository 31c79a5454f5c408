# pfs_map: what a process that subscribes to the map needs, and nothing else (Eigen only): the
# map type, B-spline evaluation, the V2V codec, the queries (pfs/map_query.hpp) and the CPM
# perception region (pfs/cpm_region.hpp). Installed with its headers and a CMake package
# (find_package(pfs), target pfs::map; cmake/InstallLibrary.cmake).
set(PFS_MAP_SOURCES
    ${CMAKE_CURRENT_SOURCE_DIR}/src/bspline.cpp
    ${CMAKE_CURRENT_SOURCE_DIR}/src/types.cpp
    ${CMAKE_CURRENT_SOURCE_DIR}/src/geo/geo.cpp
    ${CMAKE_CURRENT_SOURCE_DIR}/src/v2v/bitstream.cpp
    ${CMAKE_CURRENT_SOURCE_DIR}/src/v2v/curve_search.cpp
    ${CMAKE_CURRENT_SOURCE_DIR}/src/v2v/decoder.cpp
    ${CMAKE_CURRENT_SOURCE_DIR}/src/v2v/encoder.cpp
    ${CMAKE_CURRENT_SOURCE_DIR}/src/v2v/lattice.cpp
    ${CMAKE_CURRENT_SOURCE_DIR}/src/v2v/primitives.cpp
    ${CMAKE_CURRENT_SOURCE_DIR}/src/query/map_query.cpp
    ${CMAKE_CURRENT_SOURCE_DIR}/src/query/cpm_region.cpp)
set(PFS_MAP_HEADERS
    ${CMAKE_CURRENT_SOURCE_DIR}/include/pfs/types.hpp
    ${CMAKE_CURRENT_SOURCE_DIR}/include/pfs/pfs_map.hpp
    ${CMAKE_CURRENT_SOURCE_DIR}/include/pfs/bspline.hpp
    ${CMAKE_CURRENT_SOURCE_DIR}/include/pfs/geo.hpp
    ${CMAKE_CURRENT_SOURCE_DIR}/include/pfs/v2v_codec.hpp
    ${CMAKE_CURRENT_SOURCE_DIR}/include/pfs/map_query.hpp
    ${CMAKE_CURRENT_SOURCE_DIR}/include/pfs/cpm_region.hpp)
set(PFS_MAP_HEADERS ${PFS_MAP_HEADERS} PARENT_SCOPE)
add_library(pfs_map STATIC ${PFS_MAP_SOURCES})
add_library(pfs::map ALIAS pfs_map)
set_target_properties(pfs_map PROPERTIES EXPORT_NAME map POSITION_INDEPENDENT_CODE ON)
target_include_directories(pfs_map PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
                                          $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_compile_features(pfs_map PUBLIC cxx_std_20)
target_link_libraries(pfs_map PUBLIC Eigen3::Eigen)
pfs_project_target(pfs_map)

# pfs_core: the algorithms. Links no DDS, no YAML, no logging framework, no file I/O.
file(GLOB_RECURSE PFS_CORE_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
list(REMOVE_ITEM PFS_CORE_SOURCES ${PFS_MAP_SOURCES})
add_library(pfs_core STATIC ${PFS_CORE_SOURCES})
target_include_directories(pfs_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(pfs_core PUBLIC pfs_map Eigen3::Eigen opencv_core opencv_imgproc)
set_target_properties(pfs_core PROPERTIES POSITION_INDEPENDENT_CODE ON)
pfs_project_target(pfs_core)
