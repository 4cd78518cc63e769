# The control loop against the fake simulation (logic only; tests/sumo and tests/cli/run_test.cpp
# drive a real sumo).
mergemu_test(runtime_tests
  road_test.cpp
  served_demand_test.cpp
  control_loop_test.cpp
  mixed_traffic_test.cpp
  latency_histogram_test.cpp
  switchable_policy_test.cpp
  network_policy_test.cpp)
target_link_libraries(runtime_tests PRIVATE mergemu_runtime mergemu_sumo_testing)
