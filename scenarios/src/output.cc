#include "ijpf/scenarios/output.h"

#include <fcntl.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <filesystem>
#include <string>

#include "ijpf/scenarios/scenario.h"

namespace ijpf::scenarios {
namespace fs = std::filesystem;
namespace {
constexpr const char* kLock = ".ijpf-lock";
}

OutputFolder::OutputFolder(std::string path) : path_(std::move(path)) {
  const std::string what = "output folder " + path_;
  const std::string lock = (fs::path(path_) / kLock).string();
  // A run that made the folder and wrote nothing removes it, lock and all, as it ends; a run
  // that opened the lock file just before then holds a lock on a file no longer there. It sees
  // that (the path names another file, or none) and starts again, at most a few times.
  for (int attempt = 0;; ++attempt) {
    std::error_code ec;
    if (fs::exists(path_, ec) && !fs::is_directory(path_, ec)) throw ScenarioError(what + ": exists and is not a folder");
    if (!fs::exists(path_, ec)) {
      fs::create_directories(path_, ec);
      if (ec) throw ScenarioError(what + ": cannot be made: " + ec.message());
      created_ = true;
    }
    // The lock: held for as long as this process runs (the kernel drops it if the process dies).
    fd_ = ::open(lock.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
    if (fd_ < 0) {
      const int e = errno;
      if (created_) fs::remove(path_, ec);
      throw ScenarioError(what + ": cannot be written: " + std::strerror(e));
    }
    if (::flock(fd_, LOCK_EX | LOCK_NB) != 0) {
      char pid[32] = {0};
      const ssize_t n = ::pread(fd_, pid, sizeof pid - 1, 0);
      ::close(fd_);
      fd_ = -1;
      std::string holder = n > 0 ? std::string(pid, static_cast<std::size_t>(n)) : "";
      while (!holder.empty() && (holder.back() == '\n' || holder.back() == ' ')) holder.pop_back();
      throw ScenarioError(what + ": in use by another run" + (holder.empty() ? "" : " (PID " + holder + ")") +
                          "; choose another --out or wait for it");
    }
    struct stat held{}, named{};
    if (::fstat(fd_, &held) == 0 && ::stat(lock.c_str(), &named) == 0 && held.st_dev == named.st_dev &&
        held.st_ino == named.st_ino)
      break;
    ::close(fd_);
    fd_ = -1;
    created_ = false;
    if (attempt == 3) throw ScenarioError(what + ": removed and made again by other runs while this one started; run again");
  }
  const std::string me = std::to_string(::getpid()) + "\n";
  if (::ftruncate(fd_, 0) != 0 || ::pwrite(fd_, me.data(), me.size(), 0) != static_cast<ssize_t>(me.size())) {
    const int e = errno;
    ::close(fd_);
    fd_ = -1;
    throw ScenarioError(what + ": cannot be written: " + std::strerror(e));
  }
}

OutputFolder::~OutputFolder() {
  if (fd_ < 0) return;
  // The lock file stays (removing it would let a run waiting on the old one and a new one both
  // hold "the" lock), unless the folder goes: one this run made and wrote nothing else into.
  std::error_code ec;
  if (created_) {
    bool only_lock = true;
    for (const auto& e : fs::directory_iterator(path_, ec))
      if (e.path().filename() != kLock) only_lock = false;
    if (!ec && only_lock) {
      fs::remove(fs::path(path_) / kLock, ec);
      fs::remove(path_, ec);
    }
  }
  ::close(fd_);
}

}  // namespace ijpf::scenarios
