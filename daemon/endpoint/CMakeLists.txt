# The status and control endpoint: a pure request handler over a DaemonState snapshot,
# and an HTTP server (Boost.Beast on Boost.Asio, header-only) polled from the control loop's
# thread. Its own wire format (JSON bodies, Prometheus text) is written here with nlohmann-json.
add_library(mergemu_endpoint
  src/handler.cpp
  src/server.cpp)
target_include_directories(mergemu_endpoint PUBLIC include)
target_link_libraries(mergemu_endpoint
  PUBLIC mergemu_common Boost::headers Threads::Threads
  PRIVATE mergemu_model nlohmann_json::nlohmann_json mergemu_warnings)
