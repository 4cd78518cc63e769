if(MERGEMU_BUILD_BENCHMARKS)
  add_executable(bench_model model_bench.cpp)
  target_link_libraries(bench_model PRIVATE mergemu_model mergemu_net benchmark::benchmark mergemu_warnings)
  add_executable(bench_net net_bench.cpp)
  target_link_libraries(bench_net PRIVATE mergemu_config benchmark::benchmark mergemu_warnings)
  target_compile_definitions(bench_net PRIVATE MERGEMU_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  add_executable(bench_certificate certificate_bench.cpp)
  target_link_libraries(bench_certificate
    PRIVATE mergemu_runtime mergemu_config benchmark::benchmark mergemu_warnings)
  target_compile_definitions(bench_certificate PRIVATE MERGEMU_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  add_executable(bench_coordinator coordinator_bench.cpp)
  target_link_libraries(bench_coordinator
    PRIVATE mergemu_coordinator benchmark::benchmark mergemu_warnings)
  # The endpoint under a flood: runs the real daemon (docs/service.md).
  add_subdirectory(endpoint_flood)
endif()
