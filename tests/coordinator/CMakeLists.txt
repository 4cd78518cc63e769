mergemu_test(coordinator_tests
  cubic_test.cpp
  planner_test.cpp
  arrivals_test.cpp
  cooperation_test.cpp
  forecast_test.cpp
  policies_test.cpp
  ramp_scheduler_test.cpp
  hold_test.cpp
  road_control_test.cpp
  certificate_test.cpp
  mixed_traffic_test.cpp)
target_link_libraries(coordinator_tests PRIVATE mergemu_coordinator)
