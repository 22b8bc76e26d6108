# A program outside the vpsim tree that uses an installed vpsim as a library
# (tests/install/check_install builds and runs it; docs/architecture.md).
cmake_minimum_required(VERSION 3.25)
project(vpsim_consumer LANGUAGES CXX)
set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
add_compile_options(-ffp-contract=off)  # the golden and the model round every operation on its own
find_package(vpsim 0.1 REQUIRED)
add_executable(consumer main.cpp)
target_link_libraries(consumer PRIVATE vpsim::golden vpsim::hwmodel)
