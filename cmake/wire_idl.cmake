# Writes pfsd's IDL files with the type names that are really on the wire, for the IDL compiler
# of another DDS implementation (Cyclone DDS's idlc, RTI's rtiddsgen, ...).
#
# pfsd's IDL (idl/<pkg>/msg/<Type>.idl) is written the ROS 2 way, module <pkg>::msg, struct
# <Type>, and fastddsgen -typeros2 puts the ROS 2 DDS names on the wire: <pkg>::msg::dds_::<Type>_.
# A subscriber built from the plain files would look for pfs_msgs::msg::PfsMap and never match
# pfsd's pfs_msgs::msg::dds_::PfsMap_. This script adds the dds_ module and the trailing
# underscores (the layout, field order and bounds are unchanged, so the CDR is the same).
#
#   cmake -DIDL_DIR=idl -DOUT_DIR=/tmp/wire-idl -P cmake/wire_idl.cmake
#
# Every file holds one struct in `module <pkg> { module msg { ... }; };` (checked below).
if(NOT IDL_DIR OR NOT OUT_DIR)
  message(FATAL_ERROR "usage: cmake -DIDL_DIR=<pfsd>/idl -DOUT_DIR=<dir> -P wire_idl.cmake")
endif()
file(GLOB_RECURSE files RELATIVE ${IDL_DIR} ${IDL_DIR}/*/msg/*.idl)
if(NOT files)
  message(FATAL_ERROR "wire_idl: no */msg/*.idl under ${IDL_DIR}")
endif()
foreach(rel ${files})
  file(READ ${IDL_DIR}/${rel} text)
  string(REGEX MATCHALL "struct [A-Za-z_0-9]+" structs "${text}")
  string(REGEX MATCHALL "module msg {" mods "${text}")
  list(LENGTH structs n_structs)
  list(LENGTH mods n_mods)
  if(NOT n_structs EQUAL 1 OR NOT n_mods EQUAL 1)
    message(FATAL_ERROR "wire_idl: ${rel} is not one struct in one module msg")
  endif()
  # References pkg::msg::Type -> pkg::msg::dds_::Type_ (include lines use '/', not '::').
  string(REGEX REPLACE "([A-Za-z_0-9]+)::msg::([A-Za-z_0-9]+)" "\\1::msg::dds_::\\2_" text "${text}")
  string(REGEX REPLACE "struct ([A-Za-z_0-9]+)" "struct \\1_" text "${text}")
  string(REPLACE "module msg {" "module msg { module dds_ {" text "${text}")
  # Close module dds_ where module msg closes: the second-last "};" of the file.
  string(FIND "${text}" "};" last REVERSE)
  string(SUBSTRING "${text}" 0 ${last} head)
  string(FIND "${head}" "};" close_msg REVERSE)
  string(SUBSTRING "${text}" 0 ${close_msg} before)
  string(SUBSTRING "${text}" ${close_msg} -1 after)
  file(WRITE ${OUT_DIR}/${rel} "${before}}; ${after}")
endforeach()
