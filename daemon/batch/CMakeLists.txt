# Batch comparison: descriptive and paired bootstrap statistics over seeded runs, and the
# deterministic slicing of a batch into shards. Pure: no JSON, no processes.
add_library(mergemu_batch
  src/statistics.cpp
  src/plan.cpp
  src/report.cpp)
target_include_directories(mergemu_batch PUBLIC include)
target_link_libraries(mergemu_batch
  PUBLIC mergemu_common mergemu_model
  PRIVATE mergemu_warnings)
