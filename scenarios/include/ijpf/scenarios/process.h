// Child processes and the figures around them, for the commands that run `ijpf run` in processes
// of their own (bench table2, bench hil, sweeps): starting one with its output in a log, a number
// from metrics.json, the machine's description for BENCHMARKS.md.
#pragma once

#include <sys/types.h>

#include <initializer_list>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

namespace ijpf::scenarios {

// How a child is started: its stdout and stderr into `log` (truncated; empty: this process's
// own); with `own_group` in a process group of its own, so that a terminal's Ctrl-C reaches only
// this process, which decides what to pass on; with `stops_blocked` SIGINT and SIGTERM blocked
// until the child unblocks them itself (hal::install_stop_signals does, once its handlers are in
// place), so that a stop passed on while it starts up is held, not fatal.
struct Spawn {
  std::string log;
  bool own_group = false;
  bool stops_blocked = false;
};
// A child process (args[0] the program). Throws std::runtime_error naming `who`, the program
// and the log if it cannot start.
pid_t spawn(const std::vector<std::string>& args, const Spawn& how, const std::string& who);
// The same, output into `log`.
inline pid_t spawn_logged(const std::vector<std::string>& args, const std::string& log, const std::string& who) {
  return spawn(args, Spawn{log, false, false}, who);
}
// A number at a path of keys in a JSON document (metrics.json); NaN when a key is missing or the
// value is not a number.
double json_number(const nlohmann::json& j, std::initializer_list<const char*> path);
// A JSON file, or null when it is missing or not whole JSON (a file being written is renamed
// into place whole, so null means absent or damaged).
nlohmann::json read_json_file(const std::string& path);
// "CPU model, N cores", for BENCHMARKS.md.
std::string machine();

}  // namespace ijpf::scenarios
