# The endpoint under a flood: not a pass/fail test but a bench printing the
# control loop's steps per second quiet, under 200 connections hammering GET /status, and with
# an idle client connected. Runs the real `mergemu run` on the Bronx scenario.
add_executable(bench_endpoint_flood flood_bench.cpp)
target_link_libraries(bench_endpoint_flood
  PRIVATE Boost::headers Threads::Threads nlohmann_json::nlohmann_json mergemu_config mergemu_warnings)
target_compile_definitions(bench_endpoint_flood PRIVATE
  MERGEMU_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  MERGEMU_SCENARIO_DIR="${MERGEMU_SCENARIO_DIR}"
  MERGEMU_BINARY="$<TARGET_FILE:mergemu>")
add_dependencies(bench_endpoint_flood mergemu)
