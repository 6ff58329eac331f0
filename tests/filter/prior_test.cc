// The prior file: round trip, every kind of bad file with a one-line error naming file and
// field, and the streaming statistics against closed forms.
#include "ijpf/filter/prior.h"

#include <gtest/gtest.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>

namespace ijpf::filter {
namespace {

namespace fs = std::filesystem;

std::string good_json() {
  return R"({"format": "ijpf.prior", "version": 1, "hand": "urdf/model_o.urdf",
  "samples": 500000, "actuators": ["thumb", "right", "left"], "pose_dims": 3,
  "units": "actuator rad per POM m",
  "mean": [[10, -20, 30], [1.5, 2.5, -3.5], [0, 0, 7]],
  "std":  [[1, 2, 3], [0.5, 0.5, 0.5], [4, 4, 4]]})";
}

class PriorFiles : public ::testing::Test {
 protected:
  fs::path dir = fs::temp_directory_path() / ("ijpf_prior_test_" + std::to_string(::getpid()));
  void SetUp() override { fs::create_directories(dir); }
  void TearDown() override { fs::remove_all(dir); }
  std::string write(const std::string& name, const std::string& text) {
    const fs::path p = dir / name;
    std::ofstream(p) << text;
    return p.string();
  }
  // Loading must fail with one line that names the file and the field.
  void expect_error(const std::string& text, const std::string& field, const std::string& what) {
    const std::string path = write("bad.json", text);
    try {
      load_prior(path);
      ADD_FAILURE() << "no error for field " << field;
    } catch (const PriorError& e) {
      const std::string msg = e.what();
      EXPECT_NE(msg.find(path), std::string::npos) << msg;
      EXPECT_NE(msg.find(field), std::string::npos) << msg;
      EXPECT_NE(msg.find(what), std::string::npos) << msg;
      EXPECT_EQ(msg.find('\n'), std::string::npos) << msg;
    }
  }
  static std::string replace(std::string s, const std::string& from, const std::string& to) {
    const auto at = s.find(from);
    EXPECT_NE(at, std::string::npos) << from;
    return s.replace(at, from.size(), to);
  }
};

TEST_F(PriorFiles, LoadsEveryField) {
  const Prior p = load_prior(write("good.json", good_json()));
  EXPECT_EQ(p.actuator_count(), 3);
  EXPECT_EQ(p.pose_dims(), 3);
  EXPECT_EQ(p.samples, 500000);
  EXPECT_EQ(p.hand, "urdf/model_o.urdf");
  EXPECT_EQ(p.actuators[1], "right");
  EXPECT_EQ(p.mean(0, 1), -20.0);
  EXPECT_EQ(p.std(2, 0), 4.0);
}

TEST_F(PriorFiles, SaveThenLoadGivesTheSamePrior) {
  Prior p = load_prior(write("good.json", good_json()));
  p.mean(1, 2) = 1.0 / 3.0;  // not exact in decimal: the writer must keep every bit
  const std::string out = (dir / "saved.json").string();
  save_prior(p, out);
  const Prior q = load_prior(out);
  EXPECT_EQ(q.mean, p.mean);
  EXPECT_EQ(q.std, p.std);
  EXPECT_EQ(q.actuators, p.actuators);
  // No temporary file is left beside it.
  int files = 0;
  for (const auto& e : fs::directory_iterator(dir)) files += e.is_regular_file();
  EXPECT_EQ(files, 2);
}

TEST_F(PriorFiles, MissingFieldIsNamed) {
  expect_error(replace(good_json(), R"("hand": "urdf/model_o.urdf",)", ""), "hand", "missing");
  expect_error(replace(good_json(), R"("std":  [[1, 2, 3], [0.5, 0.5, 0.5], [4, 4, 4]])",
                       R"("notes": 1)"), "notes", "unknown field");
}

TEST_F(PriorFiles, WrongShapeIsNamed) {
  expect_error(replace(good_json(), "[0, 0, 7]]", "[0, 0, 7], [1, 1, 1]]"), "mean",
               "expected 3 rows");
  expect_error(replace(good_json(), "[0.5, 0.5, 0.5]", "[0.5, 0.5]"), "std[1]",
               "expected 3 numbers");
  expect_error(replace(good_json(), R"("pose_dims": 3)", R"("pose_dims": 4)"), "pose_dims",
               "expected 3 or 6");
}

TEST_F(PriorFiles, NonFiniteValuesAreNamed) {
  expect_error(replace(good_json(), "[10, -20, 30]", "[10, NaN, 30]"), "(file)", "not valid JSON");
  expect_error(replace(good_json(), "[10, -20, 30]", "[10, null, 30]"), "mean[0][1]",
               "expected a number");
  expect_error(replace(good_json(), "[10, -20, 30]", "[10, -20, 1e999]"), "(file)",
               "1e999");
}

TEST_F(PriorFiles, NonPositiveStdIsNamed) {
  expect_error(replace(good_json(), "[0.5, 0.5, 0.5]", "[0.5, 0, 0.5]"), "std[1][1]", "> 0");
  expect_error(replace(good_json(), "[4, 4, 4]", "[4, 4, -4]"), "std[2][2]", "> 0");
}

TEST_F(PriorFiles, NotJsonAndMissingFileAreNamed) {
  expect_error("mean: [1, 2, 3]", "(file)", "not valid JSON");
  expect_error("[1, 2, 3]", "(file)", "JSON object");
  expect_error(replace(good_json(), R"("ijpf.prior")", R"("something.else")"), "format",
               "ijpf.prior");
  try {
    load_prior((dir / "absent.json").string());
    ADD_FAILURE();
  } catch (const PriorError& e) {
    EXPECT_NE(std::string(e.what()).find("absent.json"), std::string::npos);
  }
}

TEST_F(PriorFiles, SaveRefusesAnInvalidPriorAndWritesNothing) {
  Prior p = load_prior(write("good.json", good_json()));
  p.std(0, 0) = 0.0;
  const std::string out = (dir / "invalid.json").string();
  EXPECT_THROW(save_prior(p, out), PriorError);
  EXPECT_FALSE(fs::exists(out));
}

// Samples 1..n of one entry: mean (n + 1) / 2, sample variance n (n + 1) / 12.
TEST(PriorAccumulator, MatchesClosedFormsAndMergesExactly) {
  const int n = 1001;
  PriorAccumulator all(1, 3), lo(1, 3), hi(1, 3);
  for (int i = 1; i <= n; ++i) {
    Eigen::MatrixXd x(1, 3);
    x << i, -2.0 * i, 5.0;
    all.add(x);
    (i <= 300 ? lo : hi).add(x);
  }
  lo.merge(hi);
  const double var = n * (n + 1) / 12.0;
  for (const PriorAccumulator* acc : {&all, &lo}) {
    EXPECT_EQ(acc->count(), n);
    EXPECT_NEAR(acc->mean()(0, 0), (n + 1) / 2.0, 1e-9);
    EXPECT_NEAR(acc->mean()(0, 1), -(n + 1.0), 1e-9);
    EXPECT_NEAR(acc->std()(0, 0), std::sqrt(var), 1e-9);
    EXPECT_NEAR(acc->std()(0, 1), 2 * std::sqrt(var), 1e-9);
    EXPECT_NEAR(acc->std()(0, 2), 0.0, 1e-12);
  }
}

}  // namespace
}  // namespace ijpf::filter
