# The config layer: every JSON mapping of the project's structs, and file loading.
file(GLOB mergemu_config_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
add_library(mergemu_config ${mergemu_config_sources})
target_include_directories(mergemu_config PUBLIC include)
# It maps the structs of every layer below it, so it sees all of them.
target_link_libraries(mergemu_config
  PUBLIC mergemu_common mergemu_model mergemu_net mergemu_coordinator mergemu_sumo mergemu_runtime
         mergemu_batch mergemu_endpoint nlohmann_json::nlohmann_json
  PRIVATE mergemu_warnings Boost::headers)
