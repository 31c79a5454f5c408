# Warning and sanitizer settings for the project's own targets (not for generated code).
function(pfs_project_target target)
  target_compile_options(${target} PRIVATE -Wall -Wextra -Wpedantic -Wshadow -Wconversion
                                           -Wno-sign-conversion -Wnon-virtual-dtor)
  if(PFS_WERROR)
    target_compile_options(${target} PRIVATE -Werror)
  endif()
endfunction()

if(PFS_SANITIZE)
  add_compile_options(-fsanitize=address,undefined,float-cast-overflow -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined,float-cast-overflow)
endif()

# OpenCV: Debian's narrow packages (libopencv-core-dev, -imgproc-dev, -imgcodecs-dev) ship
# headers and libraries but no OpenCVConfig.cmake (that comes only with the whole of
# libopencv-dev), so the modules are found by hand as imported targets opencv_<module>.
find_path(PFS_OPENCV_INCLUDE_DIR opencv2/core.hpp PATH_SUFFIXES opencv4 REQUIRED)
function(pfs_find_opencv_module module)
  if(TARGET opencv_${module})
    return()
  endif()
  find_library(PFS_OPENCV_${module}_LIBRARY opencv_${module} REQUIRED)
  add_library(opencv_${module} SHARED IMPORTED GLOBAL)
  set_target_properties(opencv_${module} PROPERTIES
    IMPORTED_LOCATION ${PFS_OPENCV_${module}_LIBRARY}
    INTERFACE_INCLUDE_DIRECTORIES ${PFS_OPENCV_INCLUDE_DIR})
endfunction()
