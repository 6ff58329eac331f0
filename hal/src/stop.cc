#include "ijpf/hal/stop.h"

#include <pthread.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <csignal>
#include <cstring>

namespace ijpf::hal {
namespace {

// The first stop signal. Process-directed signals can reach two threads at once, so the first is
// decided by a compare-and-swap, not a test and a store.
std::atomic<int> g_signal{0};
// The emergency write. The handler may run on any thread, so the slot is published with
// atomics (lock-free, hence async-signal-safe): the bytes are written while g_fd is -1 and
// g_fd is stored last, with release order; the handler loads it with acquire order.
std::atomic<int> g_fd{-1};
std::atomic<int> g_size{0};
std::uint8_t g_bytes[64];
static_assert(std::atomic<int>::is_always_lock_free);

extern "C" void on_stop_signal(int sig) {
  int none = 0;
  if (g_signal.compare_exchange_strong(none, sig)) return;
  // The second one: the last word to the hardware, then out (both async-signal-safe).
  const int fd = g_fd.load(std::memory_order_acquire);
  const int size = g_size.load(std::memory_order_relaxed);
  if (fd >= 0 && size > 0) {
    const ssize_t n = ::write(fd, g_bytes, static_cast<std::size_t>(size));
    (void)n;
  }
  ::_exit(128 + sig);
}

}  // namespace

void install_stop_signals() {
  struct sigaction sa{};
  sa.sa_handler = on_stop_signal;
  sigemptyset(&sa.sa_mask);
  sa.sa_flags = 0;  // no SA_RESTART: a blocking wait returns EINTR and the loop sees the flag
  sigaction(SIGINT, &sa, nullptr);
  sigaction(SIGTERM, &sa, nullptr);
  // Then both unblocked on this thread: a parent that starts this process with them blocked (a
  // local sweep, ijpf/scenarios/process.h) holds a stop sent while it starts up until it can be
  // honoured, instead of it killing the process by the default action before anything is written.
  sigset_t stops;
  sigemptyset(&stops);
  sigaddset(&stops, SIGINT);
  sigaddset(&stops, SIGTERM);
  pthread_sigmask(SIG_UNBLOCK, &stops, nullptr);
}

bool stop_requested() { return g_signal != 0; }
int stop_signal() { return g_signal; }

const char* stop_signal_name() {
  switch (g_signal.load()) {
    case SIGINT: return "SIGINT";
    case SIGTERM: return "SIGTERM";
    case 0: return "";
  }
  return "a signal";
}

void arm_emergency_write(int fd, const std::uint8_t* bytes, std::size_t size) {
  g_fd.store(-1, std::memory_order_release);
  const std::size_t n = std::min(size, sizeof g_bytes);
  std::memcpy(g_bytes, bytes, n);
  g_size.store(static_cast<int>(n), std::memory_order_relaxed);
  g_fd.store(fd, std::memory_order_release);
}

void disarm_emergency_write(int fd) {
  int armed = fd;
  g_fd.compare_exchange_strong(armed, -1, std::memory_order_acq_rel);
}

}  // namespace ijpf::hal
