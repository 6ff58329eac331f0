#include "ijpf/hal/stop.h"

#include <unistd.h>

#include <algorithm>
#include <csignal>
#include <cstring>

namespace ijpf::hal {
namespace {

volatile std::sig_atomic_t g_signal = 0;
// The emergency write: set outside the handler with the signals blocked, read inside it.
volatile std::sig_atomic_t g_fd = -1;
std::uint8_t g_bytes[64];
volatile std::sig_atomic_t g_size = 0;

extern "C" void on_stop_signal(int sig) {
  if (g_signal == 0) {
    g_signal = sig;
    return;
  }
  // The second one: the last word to the hardware, then out (both async-signal-safe).
  if (g_fd >= 0 && g_size > 0) {
    const ssize_t n = ::write(g_fd, g_bytes, static_cast<std::size_t>(g_size));
    (void)n;
  }
  ::_exit(128 + sig);
}

// Runs `f` with SIGINT and SIGTERM blocked, so the handler never sees half an update.
template <typename F>
void blocked(F f) {
  sigset_t set, old;
  sigemptyset(&set);
  sigaddset(&set, SIGINT);
  sigaddset(&set, SIGTERM);
  pthread_sigmask(SIG_BLOCK, &set, &old);
  f();
  pthread_sigmask(SIG_SETMASK, &old, nullptr);
}

}  // namespace

void install_stop_signals() {
  struct sigaction sa{};
  sa.sa_handler = on_stop_signal;
  sigemptyset(&sa.sa_mask);
  sa.sa_flags = 0;  // no SA_RESTART: a blocking wait returns EINTR and the loop sees the flag
  sigaction(SIGINT, &sa, nullptr);
  sigaction(SIGTERM, &sa, nullptr);
}

bool stop_requested() { return g_signal != 0; }
int stop_signal() { return g_signal; }

const char* stop_signal_name() {
  switch (g_signal) {
    case SIGINT: return "SIGINT";
    case SIGTERM: return "SIGTERM";
    case 0: return "";
  }
  return "a signal";
}

void arm_emergency_write(int fd, const std::uint8_t* bytes, std::size_t size) {
  blocked([&] {
    const std::size_t n = std::min(size, sizeof g_bytes);
    std::memcpy(g_bytes, bytes, n);
    g_size = static_cast<std::sig_atomic_t>(n);
    g_fd = fd;
  });
}

void disarm_emergency_write() {
  blocked([] {
    g_fd = -1;
    g_size = 0;
  });
}

void clear_stop_request() { g_signal = 0; }

}  // namespace ijpf::hal
