# The pure model: controller, closed loop, cost and optimiser. Eigen and Boost headers only.
add_library(mergemu_model
  src/params.cpp
  src/controller.cpp
  src/closed_loop.cpp
  src/dopri5.cpp
  src/settled.cpp
  src/optimizer.cpp
  src/start_gains.cpp
  src/sampling.cpp
  src/statistics.cpp)
target_include_directories(mergemu_model PUBLIC include)
target_link_libraries(mergemu_model
  PUBLIC mergemu_common Eigen3::Eigen Boost::headers Threads::Threads
  PRIVATE mergemu_warnings)
