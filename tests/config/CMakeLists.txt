file(GLOB config_test_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_test.cpp)
mergemu_test(config_tests ${config_test_sources})
target_link_libraries(config_tests PRIVATE mergemu_config)
# bad_input_test.cpp reads the shipped weights file.
target_compile_definitions(config_tests PRIVATE MERGEMU_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
