# Tests of the subcommands. cli_tests run in process through mergemu::cli::Run with string
# streams and start no sumo; cli_sumo_tests drive a real sumo on the scenarios the build made,
# in process or through the real executable (batch and service runs are its child processes).
# A new file joins cli_tests unless it is listed here.
set(cli_sumo_test_sources run_test.cpp batch_test.cpp report_test.cpp service_test.cpp
  hardening_test.cpp backends_test.cpp scenario_checks_test.cpp sumo_outputs_test.cpp
  plot_test.cpp mixed_traffic_test.cpp demand_run_test.cpp zones_run_test.cpp
  trip_metrics_run_test.cpp comfort_run_test.cpp)
file(GLOB cli_test_sources RELATIVE ${CMAKE_CURRENT_SOURCE_DIR} CONFIGURE_DEPENDS
  ${CMAKE_CURRENT_SOURCE_DIR}/*_test.cpp)
list(REMOVE_ITEM cli_test_sources ${cli_sumo_test_sources})

mergemu_test(cli_tests ${cli_test_sources})
mergemu_sumo_test(cli_sumo_tests ${cli_sumo_test_sources})
foreach(target cli_tests cli_sumo_tests)
  target_link_libraries(${target} PRIVATE mergemu_cli)
  target_compile_definitions(${target} PRIVATE MERGEMU_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
    MERGEMU_SCENARIO_DIR="${MERGEMU_SCENARIO_DIR}" MERGEMU_BINARY="$<TARGET_FILE:mergemu>")
  add_dependencies(${target} mergemu mergemu_scenarios)
endforeach()
