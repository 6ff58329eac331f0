// Helpers the bench commands share: a child process with its output in a log, a number from
// metrics.json, the machine's description for BENCHMARKS.md.
#include <fcntl.h>
#include <spawn.h>
#include <unistd.h>

#include <cmath>
#include <cstring>
#include <fstream>
#include <stdexcept>

#include "commands.h"

extern char** environ;

namespace ijpf::cli {

pid_t spawn_logged(const std::vector<std::string>& args, const std::string& log, const std::string& who) {
  posix_spawn_file_actions_t fa;
  if (int rc = posix_spawn_file_actions_init(&fa); rc != 0)
    throw std::runtime_error(who + ": posix_spawn_file_actions_init: " + std::strerror(rc));
  int rc = posix_spawn_file_actions_addopen(&fa, 1, log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  if (rc == 0) rc = posix_spawn_file_actions_adddup2(&fa, 1, 2);
  pid_t pid = -1;
  if (rc == 0) {
    std::vector<char*> argv;
    for (const auto& a : args) argv.push_back(const_cast<char*>(a.c_str()));
    argv.push_back(nullptr);
    rc = posix_spawn(&pid, argv[0], &fa, nullptr, argv.data(), environ);
  }
  posix_spawn_file_actions_destroy(&fa);
  if (rc != 0) throw std::runtime_error(who + ": could not start " + args[0] + " (log " + log + "): " + std::strerror(rc));
  return pid;
}

double json_number(const nlohmann::json& j, std::initializer_list<const char*> path) {
  const nlohmann::json* p = &j;
  for (const char* k : path) {
    if (!p->is_object() || !p->contains(k)) return NAN;
    p = &(*p)[k];
  }
  return p->is_number() ? p->get<double>() : NAN;
}

std::string machine() {
  std::ifstream in("/proc/cpuinfo");
  std::string line, model = "unknown CPU";
  while (std::getline(in, line))
    if (line.rfind("model name", 0) == 0) {
      model = line.substr(line.find(':') + 2);
      break;
    }
  return model + ", " + std::to_string(sysconf(_SC_NPROCESSORS_ONLN)) + " cores";
}

}  // namespace ijpf::cli
