// A sweep on a real Slurm cluster (issue 17, acceptance 1; label slurm). The test starts a
// one-node cluster on loopback itself: munged (unless one already answers), slurmctld and slurmd
// with a slurm.conf of its own (no systemd, no cgroups: proctrack/linuxproc, task/none, no
// accounting; ports 16817 and 16818, so a cluster already on the machine is left alone). It runs
// the six-run sweep through `--backend slurm --wait` (a job array, then the report job after it),
// then the same sweep with `--backend local`: the same metrics apart from the figures that time
// the machine, and the same report table. It stops the daemons it started by their PIDs.
//
// It needs root (slurmd, and munged as the munge user) and Debian's slurm-wlm and munge
// (scripts/setup installs them): without them it is skipped, saying which is missing, unless
// IJPF_REQUIRE_SLURM=1 (CI sets it: there a missing package or a non-root run is a failure, so that
// a setup that lost Slurm cannot pass as a skip).
#include <signal.h>

#include <cerrno>
#include <cstdio>

#include <cstdlib>
#include <thread>

#include "sweep_fixture.h"

namespace {

using namespace sweep_test;

// A program's output (stdout and stderr), or "" when it could not run.
std::string output_of(const std::string& cmd) {
  std::string text;
  if (FILE* p = ::popen(("(" + cmd + ") 2>&1").c_str(), "r")) {
    char buf[512];
    while (std::fgets(buf, sizeof buf, p)) text += buf;
    ::pclose(p);
  }
  while (!text.empty() && (text.back() == '\n' || text.back() == ' ')) text.pop_back();
  return text;
}

pid_t start(const std::vector<std::string>& args, const fs::path& log) {
  const pid_t pid = ::fork();
  if (pid == 0) {
    std::freopen(log.c_str(), "w", stdout);
    ::dup2(::fileno(stdout), 2);
    std::vector<char*> argv;
    for (const auto& a : args) argv.push_back(const_cast<char*>(a.c_str()));
    argv.push_back(nullptr);
    ::execv(argv[0], argv.data());
    ::_exit(127);
  }
  return pid;
}

bool gone(pid_t pid) { return ::kill(pid, 0) != 0 && errno == ESRCH; }

// Stops a process: SIGTERM, then SIGKILL after 20 s; reaps it if it is a child of this one.
void stop(pid_t pid) {
  if (pid <= 0) return;
  ::kill(pid, SIGTERM);
  for (int i = 0; i < 200; ++i) {
    ::waitpid(pid, nullptr, WNOHANG);
    if (gone(pid)) return;
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
  }
  ::kill(pid, SIGKILL);
  ::waitpid(pid, nullptr, 0);
}

// The cluster: started in the constructor, stopped in the destructor (whatever the test did).
class OneNodeCluster {
 public:
  explicit OneNodeCluster(const fs::path& dir) : dir_(dir) {
    fs::create_directories(dir_ / "state");
    fs::create_directories(dir_ / "spool");
    // munge: the key the package made; the daemon as the munge user, on its usual socket.
    if (output_of("munge -n | unmunge").find("STATUS:          Success") == std::string::npos) {
      fs::create_directories("/run/munge");
      std::system("chown munge:munge /run/munge");
      const std::string pidfile = (dir_ / "munged.pid").string();
      std::system(("touch " + pidfile + " && chown munge " + pidfile).c_str());
      if (std::system(("runuser -u munge -- /usr/sbin/munged --pid-file=" + pidfile).c_str()) == 0) {
        for (int i = 0; i < 50 && munged_ <= 0; ++i) {
          std::ifstream in(pidfile);
          in >> munged_;
          if (munged_ <= 0) std::this_thread::sleep_for(std::chrono::milliseconds(100));
        }
      }
      error_ = munged_ > 0 ? "" : "munged did not start";
      if (!error_.empty()) return;
    }
    const std::string host = output_of("hostname -s");
    std::string node = output_of("/usr/sbin/slurmd -C");
    node = node.substr(0, node.find('\n'));
    node = node.substr(0, node.find(" UpTime="));
    const fs::path conf = dir_ / "slurm.conf";
    std::ofstream(conf) << "ClusterName=ijpftest\n"
                        << "SlurmctldHost=" << host << "(127.0.0.1)\n"
                        << "SlurmctldPort=16817\nSlurmdPort=16818\n"
                        << "AuthType=auth/munge\nSlurmUser=root\n"
                        << "ProctrackType=proctrack/linuxproc\nTaskPlugin=task/none\n"
                        << "JobAcctGatherType=jobacct_gather/none\nAccountingStorageType=accounting_storage/none\n"
                        << "SelectType=select/cons_tres\nSelectTypeParameters=CR_Core\nMpiDefault=none\nReturnToService=2\n"
                        << "SlurmctldPidFile=" << (dir_ / "slurmctld.pid").string() << "\n"
                        << "SlurmdPidFile=" << (dir_ / "slurmd.pid").string() << "\n"
                        << "StateSaveLocation=" << (dir_ / "state").string() << "\n"
                        << "SlurmdSpoolDir=" << (dir_ / "spool").string() << "\n"
                        << "SlurmctldLogFile=" << (dir_ / "slurmctld.log").string() << "\n"
                        << "SlurmdLogFile=" << (dir_ / "slurmd.log").string() << "\n"
                        << node << " NodeAddr=127.0.0.1 State=UNKNOWN\n"
                        << "PartitionName=test Nodes=" << host << " Default=YES MaxTime=INFINITE State=UP\n";
    // No cgroups: slurmd 22.05 initialises a cgroup plugin even with proctrack/linuxproc and
    // task/none, and its autodetection fails where /sys/fs/cgroup holds no cgroup filesystem (a
    // chroot, a container), or on cgroup v2 it would want systemd over dbus. The v1 plugin over
    // an empty folder of the test's own touches no cgroup at all (slurmd reads cgroup.conf
    // beside slurm.conf).
    fs::create_directories(dir_ / "no-cgroups");
    std::ofstream(dir_ / "cgroup.conf") << "CgroupPlugin=cgroup/v1\nCgroupAutomount=no\nCgroupMountpoint="
                                        << (dir_ / "no-cgroups").string() << "\n";
    ::setenv("SLURM_CONF", conf.c_str(), 1);
    ctld_ = start({"/usr/sbin/slurmctld", "-D", "-f", conf.string()}, dir_ / "slurmctld.out");
    slurmd_ = start({"/usr/sbin/slurmd", "-D", "-f", conf.string()}, dir_ / "slurmd.out");
    for (int i = 0; i < 600; ++i) {
      if (output_of("sinfo -h -o %t") == "idle") return;
      std::this_thread::sleep_for(std::chrono::milliseconds(100));
    }
    error_ = "the node is not idle after 60 s: sinfo says '" + output_of("sinfo -h -o %t") + "'; slurmctld.log: " +
             slurp(dir_ / "slurmctld.log").substr(0, 2000) + "; slurmd.log: " + slurp(dir_ / "slurmd.log").substr(0, 2000);
  }
  ~OneNodeCluster() {
    stop(slurmd_);
    stop(ctld_);
    stop(munged_);
    ::unsetenv("SLURM_CONF");
  }
  OneNodeCluster(const OneNodeCluster&) = delete;
  OneNodeCluster& operator=(const OneNodeCluster&) = delete;
  const std::string& error() const { return error_; }

 private:
  fs::path dir_;
  pid_t munged_ = -1, ctld_ = -1, slurmd_ = -1;
  std::string error_;
};

TEST_F(Sweep, OnAOneNodeSlurmClusterTheSweepMatchesTheLocalOne) {
  const char* required = std::getenv("IJPF_REQUIRE_SLURM");
  const bool must_run = required != nullptr && std::string(required) == "1";
  for (const char* program : {"/usr/sbin/slurmctld", "/usr/sbin/slurmd", "/usr/sbin/munged", "/usr/bin/sbatch", "/usr/bin/sinfo"}) {
    if (fs::exists(program)) continue;
    if (must_run) FAIL() << program << " is missing although IJPF_REQUIRE_SLURM=1: scripts/setup installs slurm-wlm and munge";
    GTEST_SKIP() << program << " is missing: scripts/setup installs slurm-wlm and munge";
  }
  if (::geteuid() != 0) {
    if (must_run) FAIL() << "starting slurmd and munged needs root (IJPF_REQUIRE_SLURM=1)";
    GTEST_SKIP() << "starting slurmd and munged needs root";
  }
  fs::remove(dir_ / "bin" / "sbatch");  // the real one
  const OneNodeCluster cluster(dir_ / "cluster");
  ASSERT_EQ(cluster.error(), "");
  const std::string f = six_runs();
  const fs::path on_slurm = dir_ / "slurm", here = dir_ / "local";
  const Result r = ijpf("sweep " + f + " --backend slurm --wait --max-parallel 2 --time 00:10:00 --out " + on_slurm.string());
  ASSERT_EQ(r.code, 0) << r.err << r.out;
  const nlohmann::json submitted = nlohmann::json::parse(r.out);
  EXPECT_EQ(submitted["submitted"], 6);
  // The report job ran after the array: its log, and the report it wrote.
  const fs::path report_log = on_slurm / "slurm" / "logs" / ("report_" + submitted["report_job"].get<std::string>() + ".out");
  EXPECT_TRUE(fs::exists(report_log)) << report_log;
  ASSERT_TRUE(fs::exists(on_slurm / "report.md"));
  for (int i = 0; i < 6; ++i)
    EXPECT_TRUE(fs::exists(on_slurm / "slurm" / "logs" / (submitted["array_job"].get<std::string>() + "_" + std::to_string(i) + ".out"))) << i;
  const Result l = ijpf("sweep " + f + " --backend local --jobs 2 --out " + here.string());
  ASSERT_EQ(l.code, 0) << l.err;
  const nlohmann::json manifest = read_json(on_slurm / "manifest.json");
  ASSERT_EQ(manifest["runs"].size(), 6u);
  for (const auto& run : manifest["runs"]) {
    const std::string id = run["id"];
    const nlohmann::json a = read_json(on_slurm / id / "metrics.json"), b = read_json(here / id / "metrics.json");
    ASSERT_TRUE(a.is_object()) << id;
    ASSERT_TRUE(b.is_object()) << id;
    EXPECT_EQ(physics_only(a), physics_only(b)) << id;
    const nlohmann::json res = read_json(on_slurm / (id + ".result.json"));
    EXPECT_TRUE(res["exit_code"] == 0 || res["exit_code"] == 1) << res.dump();
  }
  const std::string table = main_table(slurp(on_slurm / "report.md"));
  EXPECT_FALSE(table.empty());
  EXPECT_EQ(table, main_table(slurp(here / "report.md")));
}

}  // namespace
