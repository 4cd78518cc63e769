// mergemu: the controller daemon of the seed paper; see README.md.
#include <iostream>
#include <string>
#include <vector>

#include "mergemu/cli/cli.hpp"
#include "mergemu/config/temporaries.hpp"

int main(int argc, char** argv) {
  std::ios::sync_with_stdio(false);
  // Whatever signal ends a command (SIGPIPE from `| head`, SIGHUP, SIGABRT), its temporary
  // files go with it; `mergemu run` then installs its own orderly stop over SIGINT, SIGTERM and
  // SIGHUP.
  mergemu::config::InstallTemporaryCleanup();
  const std::vector<std::string> args(argv + 1, argv + argc);
  return mergemu::cli::Run(args, {std::cin, std::cout, std::cerr});
}
