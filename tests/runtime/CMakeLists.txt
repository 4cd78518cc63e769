# The control loop against the fake simulation (logic only; tests/sumo and tests/cli/run_test.cpp
# drive a real sumo).
mergemu_test(runtime_tests
  road_test.cpp
  served_demand_test.cpp
  control_loop_test.cpp
  mixed_traffic_test.cpp
  latency_histogram_test.cpp
  switchable_policy_test.cpp
  network_policy_test.cpp
  merge_ledger_test.cpp
  trip_metrics_test.cpp)
target_link_libraries(runtime_tests PRIVATE mergemu_runtime mergemu_sumo_testing)

# The certified learned gain on fresh zones of both distributions, with the shipped network: a
# few hundred zones each in the unit suite, 10,000 each labelled `reference` (minutes).
add_executable(certified_distribution_tests certified_distribution_test.cpp)
add_executable(certified_distribution_reference_tests certified_distribution_test.cpp)
foreach(target certified_distribution_tests certified_distribution_reference_tests)
  target_link_libraries(${target}
    PRIVATE mergemu_runtime mergemu_config GTest::gtest GTest::gtest_main mergemu_warnings)
  target_compile_definitions(${target} PRIVATE MERGEMU_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
endforeach()
target_compile_definitions(certified_distribution_tests PRIVATE MERGEMU_CERTIFIED_ZONES=300)
target_compile_definitions(certified_distribution_reference_tests
  PRIVATE MERGEMU_CERTIFIED_ZONES=10000)
gtest_discover_tests(certified_distribution_tests DISCOVERY_TIMEOUT 60 PROPERTIES LABELS unit)
gtest_discover_tests(certified_distribution_reference_tests DISCOVERY_TIMEOUT 60
  PROPERTIES LABELS reference TIMEOUT 1800)
