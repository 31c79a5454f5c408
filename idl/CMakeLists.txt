# Generates C++ for every message type with fastddsgen at build time (never committed) and
# builds it into the library pfs_msgs. ROS 2 type names (pkg::msg::dds_::Type_) via -typeros2.
#
# fastddsgen regenerates every included IDL file too, so each file is generated into a scratch
# directory of its own and only its own outputs are copied to gen/<pkg>/msg/ and compiled.
# Each run has its own temporary directory too (-t): fastddsgen writes the preprocessed IDL to
# <tmp>/<Name>.idl.cc, by default in /tmp, so two runs that preprocess the same file at once (a
# parallel build: every file that includes Header.idl) deleted each other's and one generated
# no PubSubTypes ("Error copying file ...PubSubTypes.h" on a first build at -j2).
# -cs: identifiers are case sensitive, as in ROS 2's own IDL; without it fastddsgen rejects the
# member `pose` of PoseWithCovariance as a second definition of the type Pose.
find_package(fastcdr REQUIRED)
find_package(fastrtps 2.9 REQUIRED)
find_program(FASTDDSGEN fastddsgen REQUIRED)

file(GLOB_RECURSE PFS_IDL_FILES CONFIGURE_DEPENDS RELATIVE ${CMAKE_CURRENT_SOURCE_DIR}
     ${CMAKE_CURRENT_SOURCE_DIR}/*/msg/*.idl)
set(gen_root ${CMAKE_CURRENT_BINARY_DIR}/gen)
set(scratch_root ${CMAKE_CURRENT_BINARY_DIR}/scratch)
set(generated_sources)
foreach(idl ${PFS_IDL_FILES})
  get_filename_component(name ${idl} NAME_WE)
  get_filename_component(rel_dir ${idl} DIRECTORY)
  set(out_dir ${gen_root}/${rel_dir})
  set(scratch ${scratch_root}/${rel_dir}/${name})
  set(outputs ${out_dir}/${name}.h ${out_dir}/${name}.cxx
              ${out_dir}/${name}PubSubTypes.h ${out_dir}/${name}PubSubTypes.cxx)
  file(GLOB_RECURSE all_idl ${CMAKE_CURRENT_SOURCE_DIR}/*.idl)
  add_custom_command(
    OUTPUT ${outputs}
    COMMAND ${CMAKE_COMMAND} -E rm -rf ${scratch} ${scratch}.tmp
    COMMAND ${CMAKE_COMMAND} -E make_directory ${scratch} ${scratch}.tmp ${out_dir}
    COMMAND ${FASTDDSGEN} -typeros2 -cs -replace -d ${scratch} -t ${scratch}.tmp
            -I ${CMAKE_CURRENT_SOURCE_DIR}
            ${CMAKE_CURRENT_SOURCE_DIR}/${idl} > ${scratch}.log 2>&1
    COMMAND ${CMAKE_COMMAND} -E copy ${scratch}/${name}.h ${scratch}/${name}.cxx
            ${scratch}/${name}PubSubTypes.h ${scratch}/${name}PubSubTypes.cxx ${out_dir}
    DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${idl} ${all_idl}
    COMMENT "fastddsgen ${idl}"
    VERBATIM)
  list(APPEND generated_sources ${out_dir}/${name}.cxx ${out_dir}/${name}PubSubTypes.cxx)
endforeach()

add_library(pfs_msgs STATIC ${generated_sources})
target_include_directories(pfs_msgs SYSTEM PUBLIC ${gen_root})
target_link_libraries(pfs_msgs PUBLIC fastrtps fastcdr)
set_target_properties(pfs_msgs PROPERTIES POSITION_INDEPENDENT_CODE ON)
# Generated code is not ours: no -Werror, and quiet about its warnings.
target_compile_options(pfs_msgs PRIVATE -w)
