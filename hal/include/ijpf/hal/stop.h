// SIGINT and SIGTERM as a request to stop: the first signal only sets a flag (async-signal-safe);
// loops check it and leave through their normal exit, where the backend turns torque off and the
// run's outputs are written. A second signal exits at once (status 128 + signal), after writing
// the bytes a backend armed (its torque-off packet) to its port: still torque off.
#pragma once

#include <cstddef>
#include <cstdint>

namespace ijpf::hal {

void install_stop_signals();
bool stop_requested();
// "SIGINT" or "SIGTERM" once a stop was requested, else "".
const char* stop_signal_name();
// The signal's number (SIGINT, SIGTERM), 0 if none.
int stop_signal();

// What the second signal writes before it exits: up to 64 bytes to a file descriptor (a serial
// port), copied now. One at a time. Disarm before the descriptor is closed (its number is
// reused by the next file opened); disarming a descriptor that is not the armed one does nothing.
void arm_emergency_write(int fd, const std::uint8_t* bytes, std::size_t size);
void disarm_emergency_write(int fd);

}  // namespace ijpf::hal
