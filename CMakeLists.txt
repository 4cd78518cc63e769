cmake_minimum_required(VERSION 3.25)
project(mergemu VERSION 0.1.0 LANGUAGES CXX)

if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

option(MERGEMU_BUILD_TESTS "Build the GoogleTest suite" ON)
option(MERGEMU_BUILD_BENCHMARKS "Build the Google Benchmark targets" ON)
option(MERGEMU_WERROR "Treat warnings as errors" OFF)

add_library(mergemu_warnings INTERFACE)
target_compile_options(mergemu_warnings INTERFACE -Wall -Wextra -Wpedantic)
# GCC 12 reports false -Wrestrict positives inside libstdc++'s std::string concatenation at -O2
# (GCC bug 105329, fixed in 13); they are not about this project's code.
if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU" AND CMAKE_CXX_COMPILER_VERSION VERSION_LESS 13)
  target_compile_options(mergemu_warnings INTERFACE -Wno-restrict)
endif()
if(MERGEMU_WERROR)
  target_compile_options(mergemu_warnings INTERFACE -Werror)
endif()

# libFuzzer targets (tests/fuzz), clang only: every library is compiled for coverage-guided
# fuzzing with AddressSanitizer and UndefinedBehaviorSanitizer. Normal builds leave it off.
option(MERGEMU_FUZZ "Build the libFuzzer targets of tests/fuzz (clang++ only)" OFF)
if(MERGEMU_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "MERGEMU_FUZZ needs clang++ (-DCMAKE_CXX_COMPILER=clang++)")
  endif()
  add_compile_options(-fsanitize=fuzzer-no-link,address,undefined -fno-sanitize-recover=undefined
    -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined)
endif()

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(Boost 1.74 REQUIRED)
find_package(nlohmann_json 3.11 REQUIRED)
find_package(Threads REQUIRED)

# Modules opened at run time (the libsumo backend) are built here; every program of the build
# finds them through its run path.
set(MERGEMU_MODULE_DIR ${CMAKE_BINARY_DIR}/lib)
list(APPEND CMAKE_BUILD_RPATH ${MERGEMU_MODULE_DIR})

# Layers, each one library, in an order where every library follows the ones it links
# (README.md draws the graph): common (standard library only) under everything; model at the
# root of the math; net, coordinator, sumo, batch and endpoint beside each other on it; runtime
# wires coordinator, net and sumo; config maps them all to JSON; cli builds the commands on config.
add_subdirectory(daemon/common)
add_subdirectory(daemon/model)
add_subdirectory(net)
add_subdirectory(daemon/coordinator)
add_subdirectory(daemon/sumo)
add_subdirectory(daemon/batch)
add_subdirectory(daemon/endpoint)
add_subdirectory(daemon/runtime)
add_subdirectory(daemon/config)
add_subdirectory(daemon/cli)
# The SUMO scenarios: netconvert builds each network into ${CMAKE_BINARY_DIR}/scenarios/<name>/.
add_subdirectory(scenarios)

# The revision is recorded in run outputs: generated at every build (not at configure time, which
# would go stale), "-dirty" for a modified tree, "unknown" outside a git checkout.
set(mergemu_revision_header ${PROJECT_BINARY_DIR}/generated/mergemu/git_revision.hpp)
add_custom_target(mergemu_git_revision ALL
  COMMAND ${CMAKE_COMMAND} -DSOURCE_DIR=${PROJECT_SOURCE_DIR} -DOUTPUT=${mergemu_revision_header}
          -P ${PROJECT_SOURCE_DIR}/cmake/git_revision.cmake
  BYPRODUCTS ${mergemu_revision_header}
  COMMENT "Recording the git revision")
add_dependencies(mergemu_cli mergemu_git_revision)
target_include_directories(mergemu_cli PRIVATE ${PROJECT_BINARY_DIR}/generated)

add_executable(mergemu daemon/main.cpp)
target_link_libraries(mergemu PRIVATE mergemu_cli mergemu_warnings)

if(MERGEMU_FUZZ)
  add_subdirectory(tests/fuzz)
endif()

if(MERGEMU_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  add_subdirectory(tests)
endif()
