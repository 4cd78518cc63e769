mergemu_test(batch_tests
  statistics_test.cpp
  plan_test.cpp
  report_test.cpp
  batch_json_test.cpp)
target_link_libraries(batch_tests PRIVATE mergemu_batch mergemu_config)
