mergemu_test(model_tests
  controller_test.cpp
  closed_loop_test.cpp
  dopri5_test.cpp
  optimizer_test.cpp
  sampling_test.cpp
  statistics_test.cpp)
# mergemu_net for the post-merge distribution the accuracy tests draw from.
target_link_libraries(model_tests PRIVATE mergemu_model mergemu_net)
