# The mu network (seed Section 3.2): inference, the post-merge distribution and training.
# Pure: Eigen and the model only; the JSON weights format lives in the config layer.
add_library(mergemu_net
  src/mu_network.cpp
  src/mu_ensemble.cpp
  src/distribution.cpp
  src/training.cpp)
target_include_directories(mergemu_net PUBLIC include)
target_link_libraries(mergemu_net
  PUBLIC mergemu_common mergemu_model
  PRIVATE mergemu_warnings)
