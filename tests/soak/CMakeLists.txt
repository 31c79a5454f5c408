# The soak (tests/soak/soak.sh, docs/security.md): pfsd at twice the input rates with hostile
# samples mixed in. ctest runs it for SOAK seconds (default 300).
add_executable(hostile_publisher hostile_publisher.cpp)
target_link_libraries(hostile_publisher PRIVATE pfs_service)  # CLI11 comes with it
pfs_project_target(hostile_publisher)
set(PFS_SOAK_SECONDS 300 CACHE STRING "seconds of the soak test")
add_test(NAME soak.HostileAndTwiceTheRates
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/soak.sh $<TARGET_FILE:pfsd> $<TARGET_FILE:pfs>
                 $<TARGET_FILE:hostile_publisher> ${PROJECT_SOURCE_DIR} 198 199 ${PFS_SOAK_SECONDS})
# COST: started first, so its five minutes run beside the other tests instead of after them.
set_tests_properties(soak.HostileAndTwiceTheRates PROPERTIES LABELS soak TIMEOUT 900 COST 10000)
