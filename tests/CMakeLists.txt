# Tests: every tests/unit/*_test.cpp (core only), tests/service/*_test.cpp and
# tests/integration/*_test.cpp (service, DDS) becomes its own GoogleTest executable run by ctest.
# tests/bench/*_bench.cpp are Google Benchmark executables, built but not run by ctest.
find_package(GTest REQUIRED)
include(GoogleTest)

set(PFS_FIXTURE_DIR ${CMAKE_CURRENT_SOURCE_DIR}/fixtures)

function(pfs_add_tests glob_dir)
  file(GLOB tests CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${glob_dir}/*_test.cpp)
  foreach(src ${tests})
    get_filename_component(name ${src} NAME_WE)
    add_executable(${name} ${src})
    target_link_libraries(${name} PRIVATE ${ARGN} GTest::gtest GTest::gtest_main GTest::gmock)
    # Helpers shared by tests of every folder: #include "support/....hpp".
    target_include_directories(${name} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
    target_compile_definitions(${name} PRIVATE PFS_FIXTURE_DIR="${PFS_FIXTURE_DIR}"
                                               PFS_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
                                               PFS_BINARY_DIR="${PROJECT_BINARY_DIR}")
    pfs_project_target(${name})
    # The cases of a file that share one DDS domain must not run at once (ctest -j): one lock.
    set(lock)
    if(name IN_LIST PFS_ONE_DOMAIN_TESTS)
      set(lock RESOURCE_LOCK ${name})
    endif()
    gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES LABELS ${glob_dir} ${lock})
  endforeach()
endfunction()

# Test files whose cases all use one DDS domain (the others give each case its own).
set(PFS_ONE_DOMAIN_TESTS camera_only_test)
pfs_add_tests(unit pfs_core)
add_subdirectory(fuzz)  # the V2V decoder's fuzz target, run for a bounded time
if(PFS_BUILD_SERVICE)
  pfs_add_tests(service pfs_service)
  pfs_add_tests(integration pfs_service)
  add_subdirectory(interop)  # a Cyclone DDS subscriber of pfsd's topics
  add_subdirectory(soak)  # pfsd at twice the input rates with hostile samples mixed in
  # Two vehicles in network namespaces joined by a veth link, with a packet capture on the link
  # (needs root; skipped without).
  add_test(NAME network.V2vLinkBetweenTwoVehicles
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/network/v2v_link_test.sh $<TARGET_FILE:pfsd>
                   $<TARGET_FILE:pfs> ${PROJECT_SOURCE_DIR} 194 195)
  # pfs_host_links: the tests that add links to the host (veths before they move into their
  # namespaces, podman's) never run beside the experiment test, which asserts that the host's
  # links and qdiscs are what they were.
  set_tests_properties(network.V2vLinkBetweenTwoVehicles
                       PROPERTIES LABELS network TIMEOUT 120 SKIP_RETURN_CODE 77
                                  RESOURCE_LOCK pfs_host_links)
  # The CI experiment (config/experiments/ci.yaml, scripts/experiment): three vehicles in
  # network namespaces through the experiment's radio channel, 0 % then 20 % loss; ~30 s. Needs
  # root; skipped without.
  add_test(NAME network.ExperimentThreeVehicles
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/network/experiment_test.sh $<TARGET_FILE:pfsd>
                   $<TARGET_FILE:pfs> ${PROJECT_SOURCE_DIR} 226 227)
  set_tests_properties(network.ExperimentThreeVehicles
                       PROPERTIES LABELS network TIMEOUT 120 SKIP_RETURN_CODE 77
                                  RESOURCE_LOCK pfs_host_links)
  # The experiment files: the shipped ones load, a bad field is an error naming it (no root).
  add_test(NAME experiment.ConfigErrors
           COMMAND python3 ${CMAKE_CURRENT_SOURCE_DIR}/experiment/experiment_config_test.py
                   ${PROJECT_SOURCE_DIR})
  set_tests_properties(experiment.ConfigErrors PROPERTIES LABELS experiment TIMEOUT 30)
  # The container image (docker/image runtime), built from a plain build tree and run with
  # podman or Docker: this tree, or build/ of the source tree when this is the sanitizer build
  # (CI runs the tests in build-asan/ after building build/). Needs root; skipped without.
  # COST: starts first, beside the other tests (a cold run makes the base image, ~1-4 min).
  if(PFS_SANITIZE)
    set(pfs_image_build_dir_default ${PROJECT_SOURCE_DIR}/build)
  else()
    set(pfs_image_build_dir_default ${PROJECT_BINARY_DIR})
  endif()
  set(PFS_IMAGE_BUILD_DIR ${pfs_image_build_dir_default} CACHE PATH
      "Plain (non-sanitizer) build tree whose install the container image test packs")
  add_test(NAME container.ImageRunsPfsd
           COMMAND python3 ${CMAKE_CURRENT_SOURCE_DIR}/container/image_test.py ${PROJECT_SOURCE_DIR}
                   ${PFS_IMAGE_BUILD_DIR} $<TARGET_FILE:pfs> 214 215)
  set_tests_properties(container.ImageRunsPfsd
                       PROPERTIES LABELS container TIMEOUT 900 SKIP_RETURN_CODE 77 COST 8000)
  # docker/compose.yaml run for real: three vehicles exchange V2V samples (on domains 214-217).
  add_test(NAME container.ComposeThreeVehicles
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/container/compose_test.sh ${PROJECT_SOURCE_DIR}
                   ${PFS_IMAGE_BUILD_DIR} 214 215 216 217)
  # After the image test (which uses 214/215 itself and builds the layers this one reuses).
  set_tests_properties(container.ComposeThreeVehicles
                       PROPERTIES LABELS container TIMEOUT 600 SKIP_RETURN_CODE 77
                                  DEPENDS container.ImageRunsPfsd
                                  RESOURCE_LOCK "pfs_domains_214_217;pfs_host_links")
  set_tests_properties(container.ImageRunsPfsd
                       PROPERTIES RESOURCE_LOCK "pfs_domains_214_217;pfs_host_links")
  # The full multi-stage build of docker/Dockerfile (it compiles pfsd inside the image): only
  # when something under docker/ or scripts/ changed (the script says how it decides).
  add_test(NAME container.FullImageBuild
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/container/full_build_test.sh ${PROJECT_SOURCE_DIR})
  set_tests_properties(container.FullImageBuild
                       PROPERTIES LABELS container TIMEOUT 3600 SKIP_RETURN_CODE 77 COST 9000)
endif()

# The consumer library from outside: `cmake --install` into a temporary prefix, then an outside
# project (examples/acc_consumer) finds it with find_package(pfs), builds and runs.
add_test(NAME install.FindPackageFromOutside
         COMMAND ${CMAKE_COMMAND} -DBUILD_DIR=${PROJECT_BINARY_DIR} -DSOURCE_DIR=${PROJECT_SOURCE_DIR}
                 -DWORK_DIR=${CMAKE_CURRENT_BINARY_DIR}/install_test -DSANITIZE=${PFS_SANITIZE}
                 -P ${CMAKE_CURRENT_SOURCE_DIR}/install/find_package_test.cmake)
set_tests_properties(install.FindPackageFromOutside PROPERTIES LABELS install TIMEOUT 120)
if(PFS_BUILD_EXAMPLES)
  # The demo road: the car 30 m ahead limits the lane; on a 100 m left curve the kerb does.
  add_test(NAME examples.AccConsumer COMMAND acc_consumer)
  set_tests_properties(examples.AccConsumer PROPERTIES LABELS examples PASS_REGULAR_EXPRESSION
                       "free distance along the lane ahead: 29\\.[0-9]+ m, limited by an object")
  add_test(NAME examples.AccConsumerCurve COMMAND acc_consumer - 0.01)
  set_tests_properties(examples.AccConsumerCurve PROPERTIES LABELS examples PASS_REGULAR_EXPRESSION
                       "limited by an obstacle")
  if(PFS_BUILD_SERVICE)
    # Over DDS on loopback, publishing the demo road itself (domain 208).
    add_test(NAME examples.AccDds COMMAND acc_dds --domain 208 --maps 2 --timeout 20 --publish-demo)
    set_tests_properties(examples.AccDds PROPERTIES LABELS examples TIMEOUT 30 PASS_REGULAR_EXPRESSION
                         "frame odom.*limited by an object.*2 maps, 0 rejected")
  endif()
endif()

if(PFS_BUILD_BENCHMARKS)
  find_package(benchmark REQUIRED)
  file(GLOB benches CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/bench/*_bench.cpp)
  foreach(src ${benches})
    get_filename_component(name ${src} NAME_WE)
    if(NOT PFS_BUILD_SERVICE AND name MATCHES "^(e2e|real|v2v_receive)_")
      continue()  # runs pfsd over DDS, or reads real logs: needs the service
    endif()
    add_executable(${name} ${src})
    if(PFS_BUILD_SERVICE)
      target_link_libraries(${name} PRIVATE pfs_service)
    endif()
    target_link_libraries(${name} PRIVATE pfs_core benchmark::benchmark benchmark::benchmark_main)
    target_compile_definitions(${name} PRIVATE PFS_FIXTURE_DIR="${PFS_FIXTURE_DIR}")
    pfs_project_target(${name})
  endforeach()
endif()
