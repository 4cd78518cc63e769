# The small library every layer may use: the field error of Validate(), the field lists'
# name-value pairs, number formatting, FNV-1a and the parallel loop. Standard library only.
add_library(mergemu_common
  src/field_error.cpp
  src/fnv1a.cpp
  src/number.cpp)
target_include_directories(mergemu_common PUBLIC include)
target_link_libraries(mergemu_common
  PUBLIC Threads::Threads
  PRIVATE mergemu_warnings)
