#include "mergemu/config/temporaries.hpp"

#include <fcntl.h>
#include <signal.h>
#include <sys/syscall.h>
#include <unistd.h>

#include <atomic>
#include <climits>
#include <cstring>

namespace mergemu::config {
namespace {

constexpr int kSlots = 64;

struct Slot {
  std::atomic<bool> used{false};
  TemporaryGuard::Kind kind{TemporaryGuard::Kind::kFile};
  char path[PATH_MAX]{};
};

Slot g_slots[kSlots];
std::atomic<bool> g_claimed[kSlots];

// The entries of one folder, removed with unlinkat; getdents64 is a plain system call.
void RemoveFolder(const char* path) noexcept {
  const int fd = ::open(path, O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (fd >= 0) {
    alignas(8) char buffer[4096];
    for (;;) {
      const long n = ::syscall(SYS_getdents64, fd, buffer, sizeof buffer);
      if (n <= 0) break;
      for (long at = 0; at < n;) {
        // struct linux_dirent64: d_ino (8), d_off (8), d_reclen (2), d_type (1), d_name.
        unsigned short length = 0;
        std::memcpy(&length, buffer + at + 16, sizeof length);
        const char* name = buffer + at + 19;
        if (std::strcmp(name, ".") != 0 && std::strcmp(name, "..") != 0) {
          ::unlinkat(fd, name, 0);
        }
        at += length;
      }
    }
    ::close(fd);
  }
  ::rmdir(path);
}

void RemoveAndDie(int number) {
  RemoveTemporaries();
  ::signal(number, SIG_DFL);
  ::raise(number);
}

}  // namespace

TemporaryGuard::TemporaryGuard(const char* path, Kind kind) : slot_(-1) {
  if (std::strlen(path) >= PATH_MAX) return;
  for (int i = 0; i < kSlots; ++i) {
    bool expected = false;
    if (!g_claimed[i].compare_exchange_strong(expected, true)) continue;
    g_slots[i].kind = kind;
    std::strcpy(g_slots[i].path, path);
    g_slots[i].used.store(true, std::memory_order_release);
    slot_ = i;
    return;
  }
}

TemporaryGuard::~TemporaryGuard() {
  if (slot_ < 0) return;
  g_slots[slot_].used.store(false, std::memory_order_release);
  g_claimed[slot_].store(false, std::memory_order_release);
}

void RemoveTemporaries() noexcept {
  // Files first, so a folder's own temporaries are gone before it is emptied.
  for (const TemporaryGuard::Kind kind :
       {TemporaryGuard::Kind::kFile, TemporaryGuard::Kind::kFolder}) {
    for (Slot& s : g_slots) {
      if (!s.used.load(std::memory_order_acquire) || s.kind != kind) continue;
      if (kind == TemporaryGuard::Kind::kFile) {
        ::unlink(s.path);
      } else {
        RemoveFolder(s.path);
      }
    }
  }
}

void InstallTemporaryCleanup() {
  struct sigaction action {};
  action.sa_handler = RemoveAndDie;
  // SA_RESETHAND is not used: RemoveAndDie resets the action itself after the removal.
  ::sigemptyset(&action.sa_mask);
  for (const int number : {SIGPIPE, SIGHUP, SIGINT, SIGTERM, SIGABRT}) {
    ::sigaddset(&action.sa_mask, number);
  }
  for (const int number : {SIGPIPE, SIGHUP, SIGINT, SIGTERM, SIGABRT}) {
    ::sigaction(number, &action, nullptr);
  }
}

}  // namespace mergemu::config
