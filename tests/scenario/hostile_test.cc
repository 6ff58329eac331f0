// Hostile input (issue 14): every case a hostile user found that did not get a one-line error
// with exit 2, run through the `ijpf` binary as a user would. Each fails before anything moves
// (no grasp, no rendering): label unit. docs/scenarios.md states the policy checked here.
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

namespace {

namespace fs = std::filesystem;

struct Result {
  int code = -1;
  std::string err;
};

class Hostile : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::path(::testing::TempDir()) / ("ijpf_hostile_" + std::to_string(getpid()) + "_" +
                                             ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }

  std::string file(const std::string& name, const std::string& text) const {
    const std::string p = (dir_ / name).string();
    std::ofstream(p) << text;
    return p;
  }
  // Runs ijpf with `args` from the source tree; the exit code and stderr.
  Result ijpf(const std::string& args) const {
    const std::string err = (dir_ / "stderr.txt").string();
    const std::string cmd = "cd " IJPF_SOURCE_DIR " && " IJPF_BINARY " " + args + " > /dev/null 2> " + err;
    const int status = std::system(cmd.c_str());
    Result r;
    r.code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
    std::ifstream in(err);
    r.err.assign(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
    return r;
  }
  // Exit 2, one line, containing each fragment.
  void expect_one_line_error(const Result& r, std::initializer_list<std::string> fragments) const {
    EXPECT_EQ(r.code, 2) << r.err;
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
    for (const auto& f : fragments) EXPECT_NE(r.err.find(f), std::string::npos) << "'" << f << "' not in: " << r.err;
  }
  fs::path dir_;
};

const std::string kHeart = "scenarios/heart_small.yaml";

TEST_F(Hostile, SeedsAreWholeNumbersOfSixtyFourBitsOrAnError) {
  for (const char* bad : {"-1", "18446744073709551616", "1e23", "1.5", "0x10", "seven"})
    expect_one_line_error(ijpf("identify " + kHeart + " --seed " + std::string(bad) + " --out " + (dir_ / "o").string()),
                          {"--seed", "expected a whole number from 0 to 18446744073709551615", bad});
  // Given but empty is not "not given".
  expect_one_line_error(ijpf("identify " + kHeart + " --seed '' --out " + (dir_ / "o").string()),
                        {"--seed", "expected a whole number from 0 to 18446744073709551615; got ''"});
  for (const char* bad : {"-1", "18446744073709551616", "9.0e15", "1.5"})
    expect_one_line_error(ijpf("identify " + kHeart + " --set seed=" + bad + " --out " + (dir_ / "o").string()),
                          {"seed", "expected a whole number from 0 to 18446744073709551615"});
  EXPECT_FALSE(fs::exists(dir_ / "o"));  // nothing was run, nothing made
  // Every command's --seed, the benches' and the emulator's too.
  for (const std::string& command : {"bench run " + kHeart, std::string("bench camera"), std::string("bench twin"),
                                     std::string("bench filter"), std::string("bench identify"), std::string("prior"),
                                     std::string("servo-emulator")})
    expect_one_line_error(ijpf(command + " --seed -1"), {"--seed", "expected a whole number from 0 to 18446744073709551615", "-1"});
}

TEST_F(Hostile, TwinServerSettingsOutOfRangeAreNamedBeforeAnythingStarts) {
  const std::vector<std::pair<std::string, std::string>> cases = {
      {"--lockstep -1", "--lockstep"}, {"--lockstep nan", "--lockstep"}, {"--lockstep 0.12 --speed 2", "--speed"},
      {"--speed 0", "--speed"}, {"--camera-fps 500", "--camera-fps"}};
  for (const auto& [args, named] : cases)
    expect_one_line_error(ijpf("twin-server " + kHeart + " " + args + " --link " + (dir_ / "pty").string()), {named});
  EXPECT_FALSE(fs::exists(dir_ / "pty"));
}

TEST_F(Hostile, APriorThatCannotBeIdentifiedIsRefused) {
  std::ifstream in(IJPF_SOURCE_DIR "/data/model_o_prior.json");
  nlohmann::json prior = nlohmann::json::parse(in);
  prior["std"] = {{1e300, 1e300, 1e300}, {1e300, 1e300, 1e300}, {1e300, 1e300, 1e300}};
  const std::string huge = file("huge.json", prior.dump());
  expect_one_line_error(ijpf("identify " + kHeart + " --set prior=" + huge), {huge, "std[0][0]", "at most 1e6", "1e+300"});
  // The committed 6-D prior: identification here measures position only.
  expect_one_line_error(ijpf("run " + kHeart + " --set prior=data/model_o_prior_6d.json --out " + (dir_ / "o").string()),
                        {"model_o_prior_6d.json has 6 pose dimensions", "use a 3-D prior"});
}

TEST_F(Hostile, PathsHaveLimitsNamedInTheError) {
  const std::string far = file("far.csv", "0,0\n1000000,0\n");
  expect_one_line_error(ijpf("run " + kHeart + " --set path.kind=csv --set path.file=" + far),
                        {"path:", "mm across; at most 100 mm"});
  const std::string text(1000, 'I');
  expect_one_line_error(ijpf("run " + kHeart + " --set path.kind=text --set path.text=" + text), {"path.text", "at most 100 characters"});
  // 200 points back and forth over 90 mm: 17.9 m of path, 358,000 waypoints at 0.05 mm.
  std::string zigzag;
  for (int i = 0; i < 200; ++i) zigzag += (i % 2 ? "90,0\n" : "0,0\n");
  const std::string many = file("zigzag.csv", zigzag);
  expect_one_line_error(ijpf("run " + kHeart + " --set path.kind=csv --set path.file=" + many),
                        {"path: about 358", "waypoints", "at most 200000"});
  const std::string long_line = file("long.csv", "0,0\n" + std::string(2000, '1') + ",0\n");
  expect_one_line_error(ijpf("run " + kHeart + " --set path.kind=csv --set path.file=" + long_line), {"long.csv:2", "more than 1000 characters"});
  // A character the font lacks is named whole (valid UTF-8), with where it is.
  const Result r = ijpf("run " + kHeart + " --set path.kind=text --set 'path.text=A\xc3\xa9'");
  expect_one_line_error(r, {"no glyph for '\xc3\xa9' at byte 2"});
}

TEST_F(Hostile, ASquareCentreIsTwoNumbersInMillimetres) {
  // Refused while the command line is read: no grasp is made.
  for (const char* bad : {"3", "3,", "3,4,5", "x,1", "nan,0", "0,inf", "51,0", "1,2mm"})
    expect_one_line_error(ijpf(std::string("bench reach --objects yellow_pear --directions 0 --square-centre=") + bad),
                          {"--square-centre", std::string("'") + bad + "' is not X,Y in mm"});
}

TEST_F(Hostile, OutputNamesStayInsideRunsAndFoldersAreCheckedFirst) {
  const std::string escape = file("escape.yaml", "name: ../../escaped\nobject: urdf/objects/blue_prism.urdf\npath: {kind: heart}\n");
  expect_one_line_error(ijpf("run " + escape), {"escape.yaml: name:", "'../../escaped'"});
  const std::string longname = file("long.yaml", "name: " + std::string(300, 'n') + "\nobject: urdf/objects/blue_prism.urdf\npath: {kind: heart}\n");
  expect_one_line_error(ijpf("run " + longname), {"long.yaml: name: at most 100 characters; got 300"});
  // --out naming a file, and a folder that cannot be made (under /proc).
  const std::string a_file = file("a_file", "x");
  expect_one_line_error(ijpf("run " + kHeart + " --out " + a_file), {"output folder " + a_file + ": exists and is not a folder"});
  expect_one_line_error(ijpf("run " + kHeart + " --out /proc/ijpf_cannot_be_here"), {"output folder /proc/ijpf_cannot_be_here: cannot be made"});
}

TEST_F(Hostile, DescriptionsThatAreNotURDFAreBadInputAndLeaveNoFolder) {
  const std::string not_urdf = file("not.urdf", "this is not xml\n");
  for (const char* key : {"object", "hand"}) {
    const fs::path out = dir_ / (std::string("out_") + key);
    const Result r = ijpf("run " + kHeart + " --set " + key + "=" + not_urdf + " --out " + out.string());
    expect_one_line_error(r, {std::string(": ") + key + ":", not_urdf});
    EXPECT_FALSE(fs::exists(out)) << key;
  }
  // A joint with a parent that does not exist.
  std::ifstream in(IJPF_SOURCE_DIR "/urdf/model_o.urdf");
  std::string urdf((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  const std::size_t at = urdf.find("<parent link=\"");
  ASSERT_NE(at, std::string::npos);
  urdf.replace(at, 14, "<parent link=\"no_such_link_");
  const std::string bad_joint = file("bad_joint.urdf", urdf);
  expect_one_line_error(ijpf("run " + kHeart + " --set hand=" + bad_joint + " --out " + (dir_ / "o").string()), {": hand:", bad_joint});
  EXPECT_FALSE(fs::exists(dir_ / "o"));
}

TEST_F(Hostile, MalformedKeysAreNamed) {
  expect_one_line_error(ijpf("run " + kHeart + " --set name.sub=1"), {kHeart, "--set name.sub: 'name' is 'heart-small', not a section"});
  expect_one_line_error(ijpf("run " + kHeart + " --set filter.particles="), {"filter.particles: expected a number; got nothing"});
  const std::string complex_key = file("complex.yaml", "{a: 1}: 2\nname: x\n");
  expect_one_line_error(ijpf("run " + complex_key), {complex_key, "a key must be a name; got a map"});
  const std::string twice = file("twice.yaml",
                                 "name: a\nobject: urdf/objects/blue_prism.urdf\nfilter: {particles: 100, particles: 200}\npath: {kind: heart}\n");
  expect_one_line_error(ijpf("run " + twice), {twice, "filter.particles: given twice"});
}

}  // namespace
