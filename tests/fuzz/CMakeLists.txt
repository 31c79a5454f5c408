# The V2V decoder's libFuzzer target, built with clang (libFuzzer is clang's) beside the project's
# own compiler, and run by ctest for a bounded time from a seed corpus that v2v_seed_corpus
# writes at test time (docs/security.md). Without clang++ and its fuzzer runtime
# (Debian: clang, libclang-rt-14-dev) the test is skipped and says why.
add_executable(v2v_seed_corpus v2v_seed_corpus.cpp)
target_link_libraries(v2v_seed_corpus PRIVATE pfs_core)
pfs_project_target(v2v_seed_corpus)

set(PFS_FUZZ_SECONDS 60 CACHE STRING "seconds the fuzz test runs the V2V decoder's fuzz target")
find_program(PFS_CLANGXX NAMES clang++-14 clang++)
set(fuzzer "")
if(PFS_CLANGXX)
  execute_process(COMMAND ${PFS_CLANGXX} -print-runtime-dir OUTPUT_VARIABLE rt_dir
                  OUTPUT_STRIP_TRAILING_WHITESPACE ERROR_QUIET)
  if(EXISTS "${rt_dir}/libclang_rt.fuzzer-x86_64.a")
    set(fuzzer ${CMAKE_CURRENT_BINARY_DIR}/v2v_decode_fuzz)
  endif()
endif()
if(fuzzer)
  get_target_property(eigen_inc Eigen3::Eigen INTERFACE_INCLUDE_DIRECTORIES)
  # The codec's sources (core/src/v2v/*.cpp) are compiled; its private headers are dependencies.
  file(GLOB codec_sources CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/core/src/v2v/*.cpp)
  file(GLOB codec_headers CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/core/src/v2v/*.hpp)
  add_custom_command(
    OUTPUT ${fuzzer}
    COMMAND ${PFS_CLANGXX} -std=c++20 -g -O1 -fsanitize=fuzzer,address,undefined
            -fno-sanitize-recover=undefined -I${PROJECT_SOURCE_DIR}/core/include -I${eigen_inc}
            ${CMAKE_CURRENT_SOURCE_DIR}/v2v_decode_fuzz.cpp ${codec_sources}
            ${PROJECT_SOURCE_DIR}/core/src/geo/geo.cpp -o ${fuzzer}
    DEPENDS v2v_decode_fuzz.cpp ${codec_sources} ${codec_headers}
            ${PROJECT_SOURCE_DIR}/core/include/pfs/v2v_codec.hpp
            ${PROJECT_SOURCE_DIR}/core/src/geo/geo.cpp ${PROJECT_SOURCE_DIR}/core/include/pfs/geo.hpp
    COMMENT "Building the V2V decoder's fuzz target with clang (libFuzzer, ASan, UBSan)"
    VERBATIM)
  add_custom_target(v2v_decode_fuzz ALL DEPENDS ${fuzzer})
  set(fuzzer_arg ${fuzzer})
else()
  message(STATUS "clang++ with libFuzzer not found: fuzz.V2vDecoder will be skipped")
  set(fuzzer_arg "-")
endif()
add_test(NAME fuzz.V2vDecoder
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/run_v2v_fuzz.sh ${fuzzer_arg}
                 $<TARGET_FILE:v2v_seed_corpus> ${CMAKE_CURRENT_BINARY_DIR}/v2v_fuzz_run
                 ${PFS_FUZZ_SECONDS})
set_tests_properties(fuzz.V2vDecoder PROPERTIES LABELS fuzz TIMEOUT 300 SKIP_RETURN_CODE 77 COST 5000)
