// Scenario files (issue 5): every shipped scenario loads; an unknown key or a bad value is one
// line naming the file and the key.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "ijpf/scenarios/scenario.h"

namespace ijpf::scenarios {
namespace {

// The scenario files the tests write, removed when the test program ends (they were left in
// the temporary folder, a few hundred a week on a developer's machine).
struct TempFiles {
  std::vector<std::string> paths;
  ~TempFiles() {
    for (const std::string& p : paths) std::remove(p.c_str());
  }
};

std::string write(const std::string& text) {
  static int n = 0;
  static TempFiles written;
  const std::string path = ::testing::TempDir() + "ijpf_scenario_" + std::to_string(getpid()) + "_" +
                           std::to_string(n++) + ".yaml";
  std::ofstream(path) << text;
  written.paths.push_back(path);
  return path;
}

const char* kGood = "name: t\nobject: o.urdf\npath: {kind: text, text: \"I\", height_mm: 10}\n";

TEST(ScenarioFile, TheEightOfTableTwoLoad) {
  for (const char* f : {"icra_i", "icra_c", "icra_r", "icra_a", "heart_small", "heart_big", "star_pear", "brush"}) {
    const Scenario s = load_scenario(IJPF_SOURCE_DIR "/scenarios/" + std::string(f) + ".yaml");
    EXPECT_FALSE(s.name.empty());
    EXPECT_EQ(s.particles, 10000) << f;
    EXPECT_LE(s.tolerance_mm, 1.0) << f;  // the paper's 1 mm or tighter
    EXPECT_LT(s.spacing_mm, s.tolerance_mm) << f;  // the goal moves on before the POM gets there
  }
}

void expect_error(const std::string& text, const std::string& fragment, const std::vector<std::string>& sets = {}) {
  const std::string path = write(text);
  try {
    load_scenario(path, sets);
    ADD_FAILURE() << "accepted: " << text;
  } catch (const ScenarioError& e) {
    const std::string m = e.what();
    EXPECT_EQ(m.rfind(path + ": ", 0), 0u) << m;          // names the file first
    EXPECT_NE(m.find(fragment), std::string::npos) << m;  // and the key
    EXPECT_EQ(m.find('\n'), std::string::npos) << m;      // on one line
  }
}

TEST(ScenarioFile, BadInputNamesTheFileAndTheKey) {
  expect_error(std::string(kGood) + "filter: {particles: 100, sigmaa: 0.1}\n", "filter.sigmaa: unknown key");
  expect_error(std::string(kGood) + "filter: {particles: many}\n", "filter.particles: expected a number");
  expect_error(std::string(kGood) + "filter: {particles: 250.5}\n", "filter.particles: expected a whole number");
  expect_error(std::string(kGood) + "filter: {estimator: kalman}\n", "filter.estimator: expected one of");
  expect_error(std::string(kGood) + "control: {tolerance_mm: -1}\n", "control.tolerance_mm: must be between");
  expect_error(std::string(kGood) + "colour: red\n", "colour: unknown key");
  expect_error("name: t\npath: {kind: heart}\n", "object: missing");
  expect_error("name: t\nobject: o.urdf\npath: {kind: text}\n", "path.text: missing");
  expect_error("name: [t\n", "not valid YAML");
  expect_error(kGood, "filter.particles: expected a whole number", {"filter.particles=1500.5"});
  // The segment ends' tolerance cannot be wider than the tolerance, and a re-identification's
  // adoption is one of two rules.
  expect_error(std::string(kGood) + "control: {tolerance_mm: 0.15, settle_mm: 0.3}\n",
               "control.settle_mm: the tolerance at the segment ends must not be wider than control.tolerance_mm (0.15); got 0.3");
  expect_error(std::string(kGood) + "control: {settle_mm: 0.001}\n", "control.settle_mm: 0 (off) or at least 0.01");
  expect_error(std::string(kGood) + "control: {grip_floor_nm: 0.2, grip_ceiling_nm: 0.2}\n",
               "control.grip_ceiling_nm: 0 (off) or above control.grip_floor_nm (0.2 N m); got 0.2");
  expect_error(std::string(kGood) + "control: {settle_steps: 0}\n", "control.settle_steps: must be between 1 and 10000");
  expect_error(std::string(kGood) + "control: {settle_steps: 2.5}\n", "control.settle_steps: expected a whole number");
  expect_error(std::string(kGood) + "filter: {reid_adopt: sometimes}\n", "filter.reid_adopt: expected one of");
}

// Issue 19's drift scenarios: three objects, three kinds of grasp change, and bad events named.
TEST(ScenarioFile, DriftEventsLoadAndBadOnesAreNamed) {
  const Scenario tw = load_scenario(IJPF_SOURCE_DIR "/scenarios/drift_twist_heart.yaml");
  const Scenario fr = load_scenario(IJPF_SOURCE_DIR "/scenarios/drift_friction_c.yaml");
  const Scenario te = load_scenario(IJPF_SOURCE_DIR "/scenarios/drift_tendon_r.yaml");
  ASSERT_EQ(tw.events.size(), 1u);
  EXPECT_EQ(tw.events[0].kind, "push");
  EXPECT_EQ(tw.events[0].torque_nm, (std::vector<double>{0, 0, 0.01}));
  EXPECT_EQ(tw.events[0].duration_s, 0.2);
  ASSERT_EQ(fr.events.size(), 1u);
  EXPECT_EQ(fr.events[0].kind, "friction");
  EXPECT_EQ(fr.events[0].friction_scale, 0.8);
  ASSERT_EQ(te.events.size(), 1u);
  EXPECT_EQ(te.events[0].tendon, "thumb");
  EXPECT_EQ(te.events[0].lengthen_mm, 0.3);
  EXPECT_NE(tw.object, fr.object);
  EXPECT_NE(fr.object, te.object);
  EXPECT_TRUE(load_scenario(write(kGood)).events.empty());
  expect_error(std::string(kGood) + "events: {kind: push}\n", "events: expected a list of events");
  expect_error(std::string(kGood) + "events: [{at_s: 1}]\n", "events[0].kind: missing");
  expect_error(std::string(kGood) + "events: [{at_s: 1, kind: push, force_n: [1, 0, 0]}]\n", "events[0].duration_s: a push needs");
  expect_error(std::string(kGood) + "events: [{kind: push, force_n: [1, 0], duration_s: 1}]\n", "events[0].force_n: expected [x, y, z]");
  expect_error(std::string(kGood) + "events: [{kind: tendon, lengthen_mm: 1}]\n", "events[0].tendon: missing");
  expect_error(std::string(kGood) + "events: [{kind: friction, at_s: 2}, {kind: friction, at_s: 1}]\n",
               "events[1].at_s: events must be in order");
  expect_error(std::string(kGood) + "events: [{kind: wobble}]\n", "events[0].kind: expected one of");
}

TEST(ScenarioFile, SetOverridesAKey) {
  const Scenario s = load_scenario(write(kGood), {"filter.particles=2000", "seed=9", "realism.pixel_noise=0"});
  EXPECT_EQ(s.particles, 2000);
  EXPECT_EQ(s.seed, 9u);
  EXPECT_EQ(s.pixel_noise, 0.0);
}


// Files a scenario names are found from its own folder, then from the repository, so a scenario
// runs from any working directory; one named with --set is looked for from the working
// directory first. A missing one names every path tried.
TEST(ScenarioFile, FilesResolveFromTheScenariosFolderThenTheRepository) {
  namespace fs = std::filesystem;
  const fs::path dir = fs::path(::testing::TempDir()) / ("ijpf_resolve_" + std::to_string(getpid()));
  fs::create_directories(dir / "objects");
  std::ofstream(dir / "objects" / "mine.urdf") << "<robot/>";
  std::ofstream(dir / "s.yaml") << "name: t\nobject: objects/mine.urdf\npath: {kind: text, text: \"I\"}\n";
  Scenario s = load_scenario((dir / "s.yaml").string());
  resolve_files(&s);
  EXPECT_EQ(fs::path(s.object), dir / "objects" / "mine.urdf");  // beside the scenario
  EXPECT_EQ(fs::path(s.hand), fs::path(IJPF_SOURCE_DIR) / "urdf" / "model_o.urdf");  // the repository's
  EXPECT_EQ(fs::path(s.prior), fs::path(IJPF_SOURCE_DIR) / "data" / "model_o_prior.json");

  // A shipped scenario, loaded from elsewhere: its urdf/objects/... is the repository's.
  const fs::path here = fs::current_path();
  fs::current_path(dir);
  Scenario shipped = load_scenario(IJPF_SOURCE_DIR "/scenarios/icra_c.yaml");
  resolve_files(&shipped);
  EXPECT_EQ(fs::path(shipped.object), fs::path(IJPF_SOURCE_DIR) / "urdf" / "objects" / "blue_oval.urdf");
  // --set object=objects/mine.urdf: from the working directory (dir) first.
  Scenario set = load_scenario(IJPF_SOURCE_DIR "/scenarios/icra_c.yaml", {"object=objects/mine.urdf"});
  resolve_files(&set);
  EXPECT_EQ(fs::path(set.object), dir / "objects" / "mine.urdf");
  fs::current_path(here);

  std::ofstream(dir / "missing.yaml") << "name: t\nobject: objects/nope.urdf\npath: {kind: text, text: \"I\"}\n";
  Scenario missing = load_scenario((dir / "missing.yaml").string());
  try {
    resolve_files(&missing);
    ADD_FAILURE() << "a missing object file was accepted";
  } catch (const ScenarioError& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("object: no such file 'objects/nope.urdf'"), std::string::npos) << m;
    EXPECT_NE(m.find((dir / "objects" / "nope.urdf").string()), std::string::npos) << m;
    EXPECT_NE(m.find((fs::path(IJPF_SOURCE_DIR) / "objects" / "nope.urdf").string()), std::string::npos) << m;
    EXPECT_EQ(m.find('\n'), std::string::npos) << m;
  }
  fs::remove_all(dir);
}

}  // namespace
}  // namespace ijpf::scenarios
