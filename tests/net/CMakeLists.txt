mergemu_test(net_tests
  mu_network_test.cpp
  mu_ensemble_test.cpp
  distribution_test.cpp
  training_test.cpp)
target_link_libraries(net_tests PRIVATE mergemu_net)
