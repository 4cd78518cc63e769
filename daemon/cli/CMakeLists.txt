# The command line: one source file per subcommand, over the model, config and adapter layers.
file(GLOB mergemu_cli_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
add_library(mergemu_cli ${mergemu_cli_sources})
target_include_directories(mergemu_cli PUBLIC include PRIVATE src)
target_link_libraries(mergemu_cli
  PUBLIC mergemu_config mergemu_common mergemu_model mergemu_net mergemu_coordinator mergemu_sumo
         mergemu_runtime mergemu_endpoint mergemu_batch
  PRIVATE mergemu_warnings)
