// Sweeps (issue 17) that run nothing, through the `ijpf` binary: bad sweep files, and what is
// handed to Slurm, against a stand-in sbatch that records how it was called. Label unit.
#include "sweep_fixture.h"

namespace {

using namespace sweep_test;

// --- Bad sweep files: one line naming the file and the key, exit 2, nothing written or submitted.

TEST_F(Sweep, BadSweepFilesAreOneLineNamingTheFileAndTheKey) {
  struct Case {
    const char* what;
    std::string text;
    std::vector<std::string> fragments;
  };
  const std::string heart = IJPF_SOURCE_DIR "/scenarios/heart_small.yaml";
  const std::vector<Case> cases = {
      {"an unknown scenario key in the grid", "name: b\nscenarios: [" + heart + "]\nseeds: 1\ngrid: {filter.nope: [1, 2]}\n",
       {"grid.filter.nope=1", "filter.nope", "unknown key"}},
      {"an empty seed list", "name: b\nscenarios: [" + heart + "]\nseeds: []\n", {"seeds", "empty"}},
      {"no seeds", "name: b\nscenarios: [" + heart + "]\n", {"seeds", "missing"}},
      {"a glob matching nothing", "name: b\nscenarios: [nothing_here_*.yaml]\nseeds: 1-2\n", {"scenarios", "nothing_here_*.yaml", "matches no file"}},
      {"a value out of range in a variant", "name: b\nscenarios: [" + heart + "]\nseeds: 1\nvariants: {tight: {control.tolerance_mm: -1}}\n",
       {"variants.tight", "control.tolerance_mm", "between"}},
      {"an unknown key of the sweep", "name: b\nscenarios: [" + heart + "]\nseeds: 1\nseed: 2\n", {"seed", "unknown key"}},
      {"a seed that is not a number", "name: b\nscenarios: [" + heart + "]\nseeds: 1-x\n", {"seeds", "1-x"}},
      {"an empty list of values in the grid", "name: b\nscenarios: [" + heart + "]\nseeds: 1\ngrid: {filter.particles: []}\n",
       {"grid.filter.particles", "empty"}},
      {"a run option the sweep sets itself", "name: b\nscenarios: [" + heart + "]\nseeds: 1\nrun_args: [--seed, '3']\n",
       {"run_args", "--seed"}},
  };
  for (const auto& c : cases) {
    const std::string f = file("bad.yaml", c.text);
    for (const char* backend : {"local", "slurm"}) {
      const Result r = ijpf("sweep " + f + " --backend " + backend + " --out " + (dir_ / "out").string());
      EXPECT_EQ(r.code, 2) << c.what << ": " << r.err;
      EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << c.what << ": " << r.err;
      EXPECT_NE(r.err.find(f), std::string::npos) << c.what << ": the file is not named: " << r.err;
      for (const auto& frag : c.fragments) EXPECT_NE(r.err.find(frag), std::string::npos) << c.what << ": '" << frag << "' not in: " << r.err;
      EXPECT_FALSE(fs::exists(dir_ / "out")) << c.what << ": a folder was made";
      EXPECT_FALSE(sbatch_called()) << c.what << ": sbatch was called";
    }
  }
}

// --- Slurm, against the stand-in sbatch: what is submitted, in what order, with what dependency.

TEST_F(Sweep, SlurmDryRunPrintsTheArrayAndTheReportJobAndSubmitsNothing) {
  const std::string f = six_runs();
  const std::string out = (dir_ / "out").string();
  const Result r = ijpf("sweep " + f + " --backend slurm --dry-run --out " + out +
                        " --max-parallel 2 --partition short --time 00:10:00 --mem 1G --sbatch-arg=--account=lab");
  ASSERT_EQ(r.code, 0) << r.err;
  for (const char* line : {"#SBATCH --array=0-5%2\n", "#SBATCH --partition=short\n", "#SBATCH --time=00:10:00\n", "#SBATCH --mem=1G\n",
                           "#SBATCH --account=lab\n", "\"$SLURM_ARRAY_TASK_ID\"\n", "--dependency=afterany:"})
    EXPECT_NE(r.out.find(line), std::string::npos) << line << " not in:\n" << r.out;
  EXPECT_NE(r.out.find("#SBATCH --output=" + out + "/slurm/logs/%A_%a.out\n"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find(" sweep-task '" + out + "' "), std::string::npos) << r.out;
  EXPECT_NE(r.out.find(" report '" + out + "'\n"), std::string::npos) << r.out;
  EXPECT_FALSE(sbatch_called());
  EXPECT_FALSE(fs::exists(out));
}

TEST_F(Sweep, SlurmSubmitsTheArrayThenTheReportDependingOnIt) {
  const std::string f = six_runs();
  const std::string out = (dir_ / "out").string();
  const Result r = ijpf("sweep " + f + " --backend slurm --out " + out + " --max-parallel 3");
  ASSERT_EQ(r.code, 0) << r.err;
  std::vector<std::string> calls;
  std::istringstream in(slurp(dir_ / "sbatch-calls.txt"));
  for (std::string l; std::getline(in, l);) calls.push_back(l);
  ASSERT_EQ(calls.size(), 2u);
  EXPECT_EQ(calls[0], "--parsable " + out + "/slurm/array.sbatch");
  // The stand-in answered 4242 for the array: the report waits on it.
  EXPECT_EQ(calls[1], "--parsable --dependency=afterany:4242 " + out + "/slurm/report.sbatch");
  const std::string array = slurp(out + "/slurm/array.sbatch");
  EXPECT_NE(array.find("#SBATCH --array=0-5%3\n"), std::string::npos) << array;
  const nlohmann::json m = read_json(out + "/manifest.json");
  ASSERT_TRUE(m.is_object());
  EXPECT_EQ(m["runs"].size(), 6u);
  EXPECT_EQ(m["slurm"]["array_job"], "4242");
  EXPECT_EQ(m["slurm"]["report_job"], "4243");
  // Each run's id and arguments: the array task with index i runs manifest entry i.
  for (std::size_t i = 0; i < 6; ++i) {
    EXPECT_EQ(m["runs"][i]["index"], i);
    const auto args = m["runs"][i]["args"].get<std::vector<std::string>>();
    EXPECT_NE(std::find(args.begin(), args.end(), out + "/" + m["runs"][i]["id"].get<std::string>()), args.end());
  }
  EXPECT_EQ(m["runs"][0]["id"], "filter.particles=1000/icra_i-1");
  EXPECT_EQ(m["runs"][5]["id"], "filter.particles=2000/icra_i-3");
  EXPECT_EQ(nlohmann::json::parse(r.out)["array_job"], "4242");
}

}  // namespace
