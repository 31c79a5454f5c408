add_subdirectory(mcap)  # MCAP files read by the reference TypeScript reader

# Interoperability with a second DDS implementation: a Cyclone DDS subscriber of pfsd's topics,
# built from pfsd's IDL (renamed to the wire type names by cmake/wire_idl.cmake at configure
# time; the generated C is build output, never committed). Needs Debian's cyclonedds-dev and
# cyclonedds-tools (idlc), which scripts/install-deps installs.
find_package(CycloneDDS CONFIG QUIET)
find_program(CYCLONE_IDLC idlc)
find_program(PYTHON3 python3)
if(NOT CycloneDDS_FOUND OR NOT CYCLONE_IDLC OR NOT PYTHON3)
  message(WARNING "Cyclone DDS (cyclonedds-dev, cyclonedds-tools) or python3 not found: the "
                  "interoperability test is not built (scripts/install-deps installs them)")
  return()
endif()

set(wire_idl ${CMAKE_CURRENT_BINARY_DIR}/wire-idl)
set(gen ${CMAKE_CURRENT_BINARY_DIR}/gen)
file(GLOB_RECURSE idl_files CONFIGURE_DEPENDS RELATIVE ${PROJECT_SOURCE_DIR}/idl
     ${PROJECT_SOURCE_DIR}/idl/*/msg/*.idl)
# The wire IDL is written at configure time: an edited .idl must re-run it, and a type's C code
# inlines the types it includes, so every generated file depends on every .idl.
list(TRANSFORM idl_files PREPEND ${PROJECT_SOURCE_DIR}/idl/ OUTPUT_VARIABLE idl_paths)
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${idl_paths})
file(REMOVE_RECURSE ${wire_idl})
execute_process(COMMAND ${CMAKE_COMMAND} -DIDL_DIR=${PROJECT_SOURCE_DIR}/idl -DOUT_DIR=${wire_idl}
                        -P ${PROJECT_SOURCE_DIR}/cmake/wire_idl.cmake
                RESULT_VARIABLE wire_rc)
if(NOT wire_rc EQUAL 0)
  message(FATAL_ERROR "cmake/wire_idl.cmake failed on ${PROJECT_SOURCE_DIR}/idl")
endif()

# idlc writes <Type>.c/.h into its working directory and names included headers by the
# include path, so each file is compiled in gen/<pkg>/msg/.
set(cyclone_sources)
foreach(rel ${idl_files})
  get_filename_component(dir ${rel} DIRECTORY)
  get_filename_component(name ${rel} NAME_WE)
  file(MAKE_DIRECTORY ${gen}/${dir})  # the command's working directory must exist
  add_custom_command(
    OUTPUT ${gen}/${dir}/${name}.c ${gen}/${dir}/${name}.h
    COMMAND ${CYCLONE_IDLC} -x final -I ${wire_idl} ${wire_idl}/${rel}
    WORKING_DIRECTORY ${gen}/${dir}
    DEPENDS ${idl_paths}
    COMMENT "idlc ${rel}"
    VERBATIM)
  list(APPEND cyclone_sources ${gen}/${dir}/${name}.c)
endforeach()

enable_language(C)
add_executable(cyclone_subscriber cyclone_subscriber.c ${cyclone_sources})
target_include_directories(cyclone_subscriber SYSTEM PRIVATE ${gen})
target_link_libraries(cyclone_subscriber PRIVATE CycloneDDS::ddsc)

add_test(NAME interop.CycloneDdsSubscriber
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cyclone_subscriber_test.sh $<TARGET_FILE:pfsd>
                 $<TARGET_FILE:pfs> $<TARGET_FILE:cyclone_subscriber> ${PROJECT_SOURCE_DIR} 190)
set_tests_properties(interop.CycloneDdsSubscriber PROPERTIES LABELS interop TIMEOUT 120)

# A Cyclone DDS publisher of rt/pfs/v2v: pfsd must hear it, with and without multicast.
add_executable(cyclone_v2v_publisher cyclone_v2v_publisher.c ${gen}/pfs_msgs/msg/PfsMapV2V.c)
target_include_directories(cyclone_v2v_publisher SYSTEM PRIVATE ${gen})
target_link_libraries(cyclone_v2v_publisher PRIVATE CycloneDDS::ddsc)
add_test(NAME interop.CycloneDdsV2vPublisher
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cyclone_v2v_publisher_test.sh $<TARGET_FILE:pfsd>
                 $<TARGET_FILE:cyclone_v2v_publisher> ${PROJECT_SOURCE_DIR} 224)
set_tests_properties(interop.CycloneDdsV2vPublisher PROPERTIES LABELS interop TIMEOUT 120)

# A Cyclone DDS stereo camera (issue #24): full-size disparity images over UDP on loopback; at
# least 99 % must reach pfsd with the socket buffers it sizes from limits.max_image_pixels, and
# with an OS-default-sized buffer the losses must show as "degraded".
# (every type's C: the generated headers include those of the types they use)
add_executable(cyclone_disparity_publisher cyclone_disparity_publisher.c ${cyclone_sources})
target_include_directories(cyclone_disparity_publisher SYSTEM PRIVATE ${gen})
target_link_libraries(cyclone_disparity_publisher PRIVATE CycloneDDS::ddsc)
add_test(NAME interop.CycloneDdsDisparityPublisher
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cyclone_disparity_test.sh $<TARGET_FILE:pfsd>
                 $<TARGET_FILE:cyclone_disparity_publisher> ${PROJECT_SOURCE_DIR} 202)
set_tests_properties(interop.CycloneDdsDisparityPublisher PROPERTIES LABELS interop TIMEOUT 120)
