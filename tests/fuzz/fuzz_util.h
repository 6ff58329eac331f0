// Helpers for the libFuzzer targets (tests/fuzz/): the loaders read files, so an input is written
// to a scratch file of this process first. A target lets through only the error its loader
// promises (one line naming the file); anything else escaping is a finding.
#pragma once

#include <unistd.h>

#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <set>
#include <string>

namespace ijpf::fuzz {

// The scratch files go when the process exits normally (a crash leaves them for a look).
struct ScratchFiles {
  std::set<std::string> paths;
  ~ScratchFiles() {
    for (const std::string& p : paths) std::remove(p.c_str());
  }
};

inline std::string scratch(const char* suffix, const std::uint8_t* data, std::size_t size) {
  static ScratchFiles files;
  const std::string path = "/tmp/ijpf-fuzz-" + std::to_string(::getpid()) + suffix;
  files.paths.insert(path);
  std::FILE* f = std::fopen(path.c_str(), "wb");
  if (!f) std::abort();
  if (size) std::fwrite(data, 1, size, f);
  std::fclose(f);
  return path;
}

// The promise of every loader: a message on one line, naming the file.
inline void check_message(const std::string& message, const std::string& file) {
  if (message.find('\n') != std::string::npos) {
    std::fprintf(stderr, "message over more than one line: %s\n", message.c_str());
    std::abort();
  }
  if (!file.empty() && message.find(file) == std::string::npos) {
    std::fprintf(stderr, "message does not name %s: %s\n", file.c_str(), message.c_str());
    std::abort();
  }
}

}  // namespace ijpf::fuzz
