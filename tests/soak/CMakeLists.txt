# The one-hour soak of the Bronx scenario (tests/soak/run.sh): fails on an unaccounted vehicle,
# a failed run, open files growing, or resident memory growing by more than 16 MiB after warm-up.
add_test(NAME soak.bronx_one_hour
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/run.sh --duration 3600 --build ${PROJECT_BINARY_DIR}
          --max-growth-mib 16 --out ${CMAKE_CURRENT_BINARY_DIR}/bronx_one_hour)
set_tests_properties(soak.bronx_one_hour PROPERTIES LABELS soak TIMEOUT 1200)
