// SIGINT and SIGTERM as a request to stop: the handler only sets a flag (async-signal-safe);
// loops check it and leave through their normal exit, where the backend turns torque off. A
// second signal kills the process at once (the default action is restored by the first).
#pragma once

namespace ijpf::hal {

void install_stop_signals();
bool stop_requested();
// "SIGINT" or "SIGTERM" once a stop was requested, else "".
const char* stop_signal_name();

}  // namespace ijpf::hal
