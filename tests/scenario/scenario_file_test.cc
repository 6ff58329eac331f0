// Scenario files (issue 5): every shipped scenario loads; an unknown key or a bad value is one
// line naming the file and the key.
#include <gtest/gtest.h>
#include <unistd.h>

#include <fstream>

#include "ijpf/scenarios/scenario.h"

namespace ijpf::scenarios {
namespace {

std::string write(const std::string& text) {
  static int n = 0;
  const std::string path = ::testing::TempDir() + "ijpf_scenario_" + std::to_string(getpid()) + "_" +
                           std::to_string(n++) + ".yaml";
  std::ofstream(path) << text;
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
}

TEST(ScenarioFile, SetOverridesAKey) {
  const Scenario s = load_scenario(write(kGood), {"filter.particles=2000", "seed=9", "realism.pixel_noise=0"});
  EXPECT_EQ(s.particles, 2000);
  EXPECT_EQ(s.seed, 9u);
  EXPECT_EQ(s.pixel_noise, 0.0);
}

}  // namespace
}  // namespace ijpf::scenarios
