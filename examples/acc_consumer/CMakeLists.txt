# An ACC-style consumer of the PFS map, built against the installed consumer library:
#   cmake -S examples/acc_consumer -B /tmp/acc -DCMAKE_PREFIX_PATH=<pfs install prefix>
# Inside pfsd's own build it uses the in-tree target instead.
cmake_minimum_required(VERSION 3.25)
project(acc_consumer LANGUAGES CXX)
if(NOT TARGET pfs::map)
  find_package(pfs 0.1 REQUIRED)
endif()
add_executable(acc_consumer acc_consumer.cpp)
target_link_libraries(acc_consumer PRIVATE pfs::map)
target_compile_options(acc_consumer PRIVATE -Wall -Wextra)
