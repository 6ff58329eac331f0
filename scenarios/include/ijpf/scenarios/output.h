// A run's output folder, as docs/scenarios.md ("Outputs") states the policy: claimed before any
// work (a folder, writable, and not in use: a lock file in it names the run that holds it), the
// files in it written whole (a temporary file, then a rename), and, when the run stops early,
// holding what was done.
#pragma once

#include <string>

namespace ijpf::scenarios {

class OutputFolder {
 public:
  // Creates the folder if need be and takes its lock. Throws ScenarioError (exit 2) naming the
  // folder: a file of that name, a folder that cannot be made or written, or one in use by
  // another run (its PID).
  explicit OutputFolder(std::string path);
  // Releases the lock; a folder this run created and left empty is removed.
  ~OutputFolder();
  OutputFolder(const OutputFolder&) = delete;
  OutputFolder& operator=(const OutputFolder&) = delete;
  const std::string& path() const { return path_; }

 private:
  std::string path_;
  int fd_ = -1;
  bool created_ = false;
};

}  // namespace ijpf::scenarios
