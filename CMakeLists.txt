cmake_minimum_required(VERSION 3.25)
project(vpsim VERSION 0.1 LANGUAGES CXX)

# Release by default: the golden and the simulator are only useful fast.
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

# Bit-exactness between golden and hardware model depends on every float
# operation being rounded on its own: no FMA contraction, no fast-math.
add_compile_options(-Wall -Wextra -ffp-contract=off -fno-fast-math)
# The Python module (tools/python) links the libraries into a shared object,
# so they are position-independent; without semantic interposition, so that
# calls inside a library stay direct and inlinable as in an executable.
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
add_compile_options(-fno-semantic-interposition)

option(VPSIM_SANITIZE "Build with AddressSanitizer + UndefinedBehaviorSanitizer" OFF)
if(VPSIM_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-sanitize-recover=all -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined)
endif()

# libFuzzer harnesses (tests/fuzz, clang only): every library gets coverage
# instrumentation; the harnesses themselves link with -fsanitize=fuzzer.
option(VPSIM_FUZZ "Build the libFuzzer harnesses in tests/fuzz (clang; use with VPSIM_SANITIZE)" OFF)
if(VPSIM_FUZZ)
  add_compile_options(-fsanitize=fuzzer-no-link)
  add_link_options(-fsanitize=fuzzer-no-link)
endif()

include(cmake/Dependencies.cmake)

# Every library of the project includes from the source root ("golden/frame/frame.h").
function(vpsim_library_includes lib)
  target_include_directories(${lib} PUBLIC $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}> $<INSTALL_INTERFACE:include/vpsim>)
endfunction()

enable_testing()
add_subdirectory(sim)
add_subdirectory(golden)
add_subdirectory(hwmodel)
add_subdirectory(traces)
add_subdirectory(tools)
add_subdirectory(tests)
if(VPSIM_FUZZ)
  add_subdirectory(tests/fuzz)
endif()
include(cmake/Install.cmake)
