mergemu_test(model_tests
  controller_test.cpp
  closed_loop_test.cpp
  dopri5_test.cpp
  optimizer_test.cpp
  start_gains_test.cpp
  sampling_test.cpp
  statistics_test.cpp)
# mergemu_net for the post-merge distribution the accuracy tests draw from.
target_link_libraries(model_tests PRIVATE mergemu_model mergemu_net)
# The integrator's own header (the screen's cut-off) is private to the library.
target_include_directories(model_tests PRIVATE ${PROJECT_SOURCE_DIR}/daemon/model/src)

# The optimiser against its reference on 2,000 fresh zones: minutes, so labelled apart.
add_executable(model_reference_tests optimizer_reference_test.cpp)
target_link_libraries(model_reference_tests
  PRIVATE mergemu_model mergemu_net GTest::gtest GTest::gtest_main mergemu_warnings)
gtest_discover_tests(model_reference_tests DISCOVERY_TIMEOUT 60
  PROPERTIES LABELS reference TIMEOUT 1800)
