# The ACC example over DDS, built in pfsd's tree (it uses the service's MapSubscriber).
add_executable(acc_dds acc_dds.cpp)
target_link_libraries(acc_dds PRIVATE pfs_service)
pfs_project_target(acc_dds)
