# Unit tests of the boundary's logic (RoadPath, options, the fake): no SUMO process.
# attach_handshake_test.cpp serves fake TCP peers (and python3's HTTP server) to the check before
# attaching.
mergemu_test(sumo_unit_tests road_path_test.cpp options_test.cpp fake_simulation_test.cpp
  attach_handshake_test.cpp)
target_link_libraries(sumo_unit_tests PRIVATE mergemu_sumo mergemu_sumo_testing Threads::Threads)
target_include_directories(sumo_unit_tests PRIVATE ${PROJECT_SOURCE_DIR}/daemon/sumo/src)

# Integration tests against a real `sumo`, launched by the tests, on every backend. Each test is
# its own ctest entry and so its own process, which libsumo needs (one simulation per process).
mergemu_sumo_test(sumo_integration_tests sumo_integration_test.cpp traci_batched_test.cpp)
target_link_libraries(sumo_integration_tests PRIVATE mergemu_sumo Threads::Threads)
# The attach test starts its own sumo child with the adapter's process helper.
target_include_directories(sumo_integration_tests PRIVATE ${PROJECT_SOURCE_DIR}/daemon/sumo/src)
target_compile_definitions(sumo_integration_tests PRIVATE
  MERGEMU_SCENARIO_DIR="${MERGEMU_SCENARIO_DIR}")
add_dependencies(sumo_integration_tests mergemu_scenarios)

# The bare loop's cost on each backend (run by hand; see docs/sumo.md), not a test.
add_executable(sumo_loop_bench sumo_loop_bench.cpp)
target_link_libraries(sumo_loop_bench PRIVATE mergemu_sumo mergemu_warnings)
target_include_directories(sumo_loop_bench PRIVATE ${PROJECT_SOURCE_DIR}/daemon/sumo/src)
