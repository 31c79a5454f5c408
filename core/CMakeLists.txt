# pfs_core: the algorithms. Links no DDS, no YAML, no logging framework, no file I/O.
file(GLOB_RECURSE PFS_CORE_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
add_library(pfs_core STATIC ${PFS_CORE_SOURCES})
target_include_directories(pfs_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(pfs_core PUBLIC Eigen3::Eigen opencv_core opencv_imgproc)
set_target_properties(pfs_core PROPERTIES POSITION_INDEPENDENT_CODE ON)
pfs_project_target(pfs_core)
