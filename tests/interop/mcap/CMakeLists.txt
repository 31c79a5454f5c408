# MCAP interoperability: pfsd's writer against the reference TypeScript reader (@mcap/core via
# npm, installed into the build tree at test time; skipped when npm or the registry is absent).
add_executable(mcap_sample_writer mcap_sample_writer.cpp)
target_link_libraries(mcap_sample_writer PRIVATE pfs_service)
pfs_project_target(mcap_sample_writer)

add_test(NAME interop.McapReferenceReader
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/mcap_interop_test.sh
                 $<TARGET_FILE:mcap_sample_writer> ${CMAKE_CURRENT_SOURCE_DIR}
                 ${CMAKE_CURRENT_BINARY_DIR}/node)
set_tests_properties(interop.McapReferenceReader
                     PROPERTIES LABELS interop TIMEOUT 600 SKIP_RETURN_CODE 77)

# The same reader on the files the commands write: pfs record (ended, and killed with SIGKILL)
# and pfs replay --offline, checked against what pfsd::mcap::Reader reads from them. DDS on
# loopback, domain 197. Both tests install into the same node/ directory: never at once.
add_test(NAME interop.McapReferenceReaderOnRecordings
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/mcap_recordings_test.sh $<TARGET_FILE:pfsd>
                 $<TARGET_FILE:pfs> $<TARGET_FILE:mcap_sample_writer> ${CMAKE_CURRENT_SOURCE_DIR}
                 ${PROJECT_SOURCE_DIR} ${CMAKE_CURRENT_BINARY_DIR}/node 197)
set_tests_properties(interop.McapReferenceReaderOnRecordings
                     PROPERTIES LABELS interop TIMEOUT 300 SKIP_RETURN_CODE 77)
set_tests_properties(interop.McapReferenceReader interop.McapReferenceReaderOnRecordings
                     PROPERTIES RESOURCE_LOCK mcap_reference_reader_node)
