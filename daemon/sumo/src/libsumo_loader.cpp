// The libsumo backend on demand: libsumocpp.so is large, and loading it costs every process that
// links it about a quarter of a second of symbol relocation (an empty program: 1 ms; linked
// with libtracicpp.so: 19 ms; with libsumocpp.so: 256 ms, measured). So the backend lives in a
// module of its own, libmergemu_libsumo.so, opened here the first time a libsumo simulation is
// launched; the other backends and the commands that run no simulation never load it. The
// module is found through the program's run path (the build's `lib` folder).
#include <dlfcn.h>

#include <mutex>
#include <string>

#include "backends.hpp"

namespace mergemu::sumo::detail {
namespace {

using LaunchEntry = void (*)(const LaunchOptions*, OpenResult*);

constexpr const char* kModule = "libmergemu_libsumo.so";
constexpr const char* kEntry = "mergemu_launch_libsumo";

struct Loaded {
  LaunchEntry launch{nullptr};
  std::string error;
};

// Opened once and never closed: libsumo's state is global to the process.
const Loaded& Module() {
  static const Loaded loaded = [] {
    Loaded out;
    void* handle = ::dlopen(kModule, RTLD_NOW | RTLD_LOCAL);
    if (handle == nullptr) {
      const char* why = ::dlerror();
      out.error = std::string("cannot load ") + kModule + " (" + (why ? why : "unknown") + ")";
      return out;
    }
    out.launch = reinterpret_cast<LaunchEntry>(::dlsym(handle, kEntry));
    if (out.launch == nullptr) out.error = std::string(kModule) + " has no " + kEntry;
    return out;
  }();
  return loaded;
}

}  // namespace

OpenResult LaunchLibsumo(const LaunchOptions& options) {
  const Loaded& module = Module();
  if (module.launch == nullptr) {
    return {{StatusCode::kLaunchFailed, "the libsumo backend is not available: " + module.error},
            nullptr};
  }
  OpenResult result;
  module.launch(&options, &result);
  return result;
}

}  // namespace mergemu::sumo::detail
