include(GoogleTest)

# Every test carries one ctest label, so that a subset runs on its own:
#   unit  logic only, no SUMO process: `ctest -L unit` runs in seconds;
#   sumo  drives a real sumo (or the real executable against one);
#   soak  the one-hour soak (tests/soak);
#   lint  source checks over the whole tree (tests/lint).
# mergemu_test(NAME SOURCES...): a test executable of unit tests, discovered into ctest.
# mergemu_sumo_test(NAME SOURCES...): the same, labelled sumo.
function(mergemu_labelled_test name label)
  add_executable(${name} ${ARGN})
  target_link_libraries(${name} PRIVATE GTest::gtest GTest::gtest_main mergemu_warnings)
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES LABELS ${label})
endfunction()
function(mergemu_test name)
  mergemu_labelled_test(${name} unit ${ARGN})
endfunction()
function(mergemu_sumo_test name)
  mergemu_labelled_test(${name} sumo ${ARGN})
endfunction()

if(MERGEMU_BUILD_BENCHMARKS)
  find_package(benchmark REQUIRED)
endif()

# One directory per layer, mirroring daemon/ and net/.
add_subdirectory(model)
add_subdirectory(net)
add_subdirectory(coordinator)
add_subdirectory(config)
add_subdirectory(sumo)
add_subdirectory(runtime)
add_subdirectory(endpoint)
add_subdirectory(batch)
add_subdirectory(cli)
add_subdirectory(bench)
add_subdirectory(soak)
add_subdirectory(lint)
