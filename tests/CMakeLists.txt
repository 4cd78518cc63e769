include(GoogleTest)

# mergemu_test(NAME SOURCES...): one test executable, discovered into ctest.
function(mergemu_test name)
  add_executable(${name} ${ARGN})
  target_link_libraries(${name} PRIVATE GTest::gtest GTest::gtest_main mergemu_warnings)
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60)
endfunction()

if(MERGEMU_BUILD_BENCHMARKS)
  find_package(benchmark REQUIRED)
endif()

# One directory per layer, mirroring daemon/ and net/.
foreach(layer model net coordinator config sumo runtime endpoint batch cli bench soak)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${layer}/CMakeLists.txt)
    add_subdirectory(${layer})
  endif()
endforeach()
