# libFuzzer targets, built only with -DMERGEMU_FUZZ=ON and clang++; the top-level
# CMakeLists.txt compiles every library with -fsanitize=fuzzer-no-link,address,undefined.
# run.sh builds them and runs each for a bounded time on a copy of its seed corpus in corpus/.
#   fuzz_config   bytes -> config text -> config::ParseConfig, the run's checks, a round trip
#   fuzz_weights  bytes -> config::ParseNetFile (as written, and re-hashed) -> CheckTrainedFor,
#                 net::MuNetwork and one inference; and config::ParseNetworkSet -> net::MuEnsemble
#   fuzz_request  bytes -> Beast's request parser (the server's limits) -> endpoint::HandleRequest
function(mergemu_fuzzer name)
  add_executable(${name} ${name}.cpp)
  target_link_options(${name} PRIVATE -fsanitize=fuzzer)
  target_link_libraries(${name} PRIVATE mergemu_warnings ${ARGN})
endfunction()

mergemu_fuzzer(fuzz_config mergemu_config)
mergemu_fuzzer(fuzz_weights mergemu_config mergemu_net)
# Ensemble inputs name their members relative to the seed corpus's network files.
target_compile_definitions(fuzz_weights PRIVATE
  MERGEMU_FUZZ_MEMBERS_DIR="${CMAKE_CURRENT_SOURCE_DIR}/corpus/weights")
mergemu_fuzzer(fuzz_request mergemu_endpoint Boost::headers)
add_custom_target(mergemu_fuzzers DEPENDS fuzz_config fuzz_weights fuzz_request)
