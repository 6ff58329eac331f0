// The fixture of the sweep tests (issue 17): a folder per test, a stand-in sbatch first on PATH
// that records each call and answers with a job id, and ijpf run from the source tree.
#pragma once

#include <gtest/gtest.h>
#include <signal.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <map>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

namespace sweep_test {

namespace fs = std::filesystem;

struct Result {
  int code = -1;
  std::string out, err;
};

inline std::string slurp(const fs::path& p) {
  std::ifstream in(p);
  return std::string((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
}

inline nlohmann::json read_json(const fs::path& p) {
  std::ifstream in(p);
  if (!in) return nullptr;
  return nlohmann::json::parse(in, nullptr, false);
}

// metrics.json without the figures that time the machine.
inline nlohmann::json physics_only(nlohmann::json m) {
  m.erase("wall_time_s");
  if (m.contains("identification")) m["identification"].erase("filter_hz");
  return m;
}

// The report's main table: the lines from its header to the first blank line after it.
inline std::string main_table(const std::string& md) {
  const std::size_t a = md.find("| group | scenario |");
  if (a == std::string::npos) return "";
  const std::size_t b = md.find("\n\n", a);
  return md.substr(a, b == std::string::npos ? std::string::npos : b - a);
}

class Sweep : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::path(::testing::TempDir()) /
           ("ijpf_sweep_" + std::to_string(getpid()) + "_" + ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_ / "bin");
    // A stand-in sbatch: records its arguments (one call per line) and the script it was given,
    // and answers with a job id as `sbatch --parsable` does.
    const fs::path fake = dir_ / "bin" / "sbatch";
    std::ofstream(fake) << "#!/bin/sh\n"
                        << "echo \"$*\" >> " << (dir_ / "sbatch-calls.txt").string() << "\n"
                        << "n=$(wc -l < " << (dir_ / "sbatch-calls.txt").string() << ")\n"
                        << "echo $((4241 + n))\n";
    fs::permissions(fake, fs::perms::owner_all);
  }
  void TearDown() override {
    if (!HasFailure()) fs::remove_all(dir_);
  }
  std::string file(const std::string& name, const std::string& text) const {
    const std::string p = (dir_ / name).string();
    std::ofstream(p) << text;
    return p;
  }
  // ijpf with `args`, from the source tree, the stand-in sbatch first on PATH.
  Result ijpf(const std::string& args) const {
    const std::string out = (dir_ / "stdout.txt").string(), err = (dir_ / "stderr.txt").string();
    const std::string cmd = "cd " IJPF_SOURCE_DIR " && PATH=" + (dir_ / "bin").string() + ":$PATH " IJPF_BINARY " " + args + " > " +
                            out + " 2> " + err;
    const int status = std::system(cmd.c_str());
    Result r;
    r.code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
    r.out = slurp(out);
    r.err = slurp(err);
    return r;
  }
  bool sbatch_called() const { return fs::exists(dir_ / "sbatch-calls.txt"); }
  // Six runs: the letter I, seeds 1 to 3, 1,000 and 2,000 particles, at the paper's settings.
  std::string six_runs(const std::string& extra = "") const {
    return file("six.yaml", "name: six\n"
                            "scenarios: [" IJPF_SOURCE_DIR "/scenarios/icra_i.yaml]\n"
                            "seeds: 1-3\n"
                            "grid: {filter.particles: [1000, 2000]}\n"
                            "set: {control.tolerance_mm: 1, control.spacing_mm: 0.5}\n" +
                                extra);
  }
  fs::path dir_;
};

}  // namespace sweep_test
