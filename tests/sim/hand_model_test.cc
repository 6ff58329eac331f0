// The hand description: urdf/model_o.urdf loads with its tendons, geometry matches model-o.md,
// and bad files give one-line errors naming the file and the element.
#include "ijpf/sim/hand_model.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <sstream>

namespace ijpf::sim {
namespace {

namespace fs = std::filesystem;
const std::string kUrdf = IJPF_SOURCE_DIR "/urdf/model_o.urdf";

std::string read(const std::string& path) {
  std::ifstream in(path);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

TEST(HandModel, LoadsTheModelO) {
  const HandModel m = load_hand_model(kUrdf);
  EXPECT_EQ(m.name, "model_o");
  EXPECT_EQ(m.links[0].name, "palm");
  ASSERT_EQ(m.tendons.size(), 3u);
  for (const Tendon& t : m.tendons) {
    EXPECT_DOUBLE_EQ(t.spool_radius, 0.0105);
    ASSERT_EQ(t.pulleys.size(), 2u);
    EXPECT_DOUBLE_EQ(t.pulleys[0].moment_arm, 0.0035);
    EXPECT_DOUBLE_EQ(t.pulleys[1].moment_arm, 0.0041);
  }
  EXPECT_EQ(m.abduction_joints.size(), 2u);  // right_swivel and its mimic left_swivel
  EXPECT_NEAR(m.abduction_hold, M_PI / 4, 1e-12);
  EXPECT_GE(m.camera_link, 0);
  // Parents before children.
  for (std::size_t l = 1; l < m.links.size(); ++l)
    EXPECT_LT(m.joints[m.links[l].parent_joint].parent_link, static_cast<int>(l));
}

// Straight fingers (all joints 0, swivels at psi): fingertip = mount + (0, 0, 19.4 + 62.5 + 48)
// mm above the palm (model-o.md); the thumb's mount is at (0, 40) mm, the swivels at (+-26, -30.4).
TEST(HandModel, StraightFingertipsAreWhereTheCadPutsThem) {
  const HandModel m = load_hand_model(kUrdf);
  std::vector<double> q(m.joints.size(), 0.0);
  const double tip_height = 0.0194 + 0.0625 + 0.048;
  struct Case { const char* link; double x, y; };
  for (const Case& c : {Case{"thumb_distal", 0.0, 0.040}, Case{"right_distal", 0.026, -0.0304},
                        Case{"left_distal", -0.026, -0.0304}}) {
    const Eigen::Vector3d tip = m.link_pose(m.link_index(c.link), q) * Eigen::Vector3d(0, 0, 0.048);
    EXPECT_NEAR(tip.x(), c.x, 1e-12) << c.link;
    EXPECT_NEAR(tip.y(), c.y, 1e-12) << c.link;
    EXPECT_NEAR(tip.z(), tip_height, 1e-12) << c.link;
  }
  // Curling: positive proximal angles move each fingertip toward the palm centre, the swivelled
  // fingers along the direction psi sets (45 degrees: toward the thumb and the other finger).
  const int rs = m.joint_index("right_swivel"), ls = m.joint_index("left_swivel");
  q[rs] = q[ls] = M_PI / 4;
  for (const char* f : {"thumb", "right", "left"}) {
    const int tip = m.link_index(std::string(f) + "_distal");
    const Eigen::Vector3d straight = m.link_pose(tip, q).translation();
    q[m.joint_index(std::string(f) + "_proximal")] = 0.3;
    const Eigen::Vector3d curled = m.link_pose(tip, q).translation();
    q[m.joint_index(std::string(f) + "_proximal")] = 0.0;
    EXPECT_LT(curled.head<2>().norm(), straight.head<2>().norm()) << f;
    if (std::string(f) == "right") {
      EXPECT_GT((curled - straight).y(), 0.0);  // toward the thumb
      EXPECT_LT((curled - straight).x(), 0.0);  // toward the left finger
    }
  }
}

class BadHandFiles : public ::testing::Test {
 protected:
  fs::path dir = fs::temp_directory_path() / ("ijpf_hand_test_" + std::to_string(::getpid()));
  void SetUp() override { fs::create_directories(dir); }
  void TearDown() override { fs::remove_all(dir); }
  void expect_error(const std::string& text, const std::string& element, const std::string& what) {
    const std::string path = (dir / "hand.urdf").string();
    std::ofstream(path) << text;
    try {
      load_hand_model(path);
      ADD_FAILURE() << "no error for " << element;
    } catch (const HandModelError& e) {
      const std::string msg = e.what();
      EXPECT_NE(msg.find(path), std::string::npos) << msg;
      EXPECT_NE(msg.find(element), std::string::npos) << msg;
      EXPECT_NE(msg.find(what), std::string::npos) << msg;
      EXPECT_EQ(msg.find('\n'), std::string::npos) << msg;
    }
  }
  static std::string replace(std::string s, const std::string& from, const std::string& to) {
    const auto at = s.find(from);
    EXPECT_NE(at, std::string::npos) << from;
    return at == std::string::npos ? s : s.replace(at, from.size(), to);
  }
  const std::string good = read(kUrdf);
};

TEST_F(BadHandFiles, NoTendonDataIsNamed) {
  std::string text = good;
  for (auto at = text.find("<ijpf:tendon"); at != std::string::npos; at = text.find("<ijpf:tendon")) {
    const auto end = text.find("</ijpf:tendon>", at) + std::string("</ijpf:tendon>").size();
    text.erase(at, end - at);
  }
  expect_error(text, "<robot>", "no <ijpf:tendon>");
}

TEST_F(BadHandFiles, UnknownJointIsNamed) {
  expect_error(replace(good, R"(joint="right_distal" moment_arm)", R"(joint="right_tip" moment_arm)"),
               "ijpf:tendon name=\"right\"", "unknown joint 'right_tip'");
}

TEST_F(BadHandFiles, NonPositiveMassIsNamed) {
  expect_error(replace(good, R"(<mass value="0.015"/>)", R"(<mass value="-0.015"/>)"),
               "link 'thumb_proximal'", "must be > 0");
}

TEST_F(BadHandFiles, BadNumbersAndXmlAreNamed) {
  expect_error(replace(good, R"(name="thumb" actuator="thumb" spool_radius="0.0105")",
                       R"(name="thumb" actuator="thumb" spool_radius="-1")"),
               "ijpf:tendon name=\"thumb\"", "spool_radius must be > 0");
  expect_error(replace(good, "</robot>", ""), "line", "not valid XML");
  expect_error(replace(good, R"(<child link="right_distal"/>)", R"(<child link="nowhere"/>)"),
               "<robot>", "urdfdom rejected it");
}

TEST_F(BadHandFiles, MissingFileIsNamed) {
  try {
    load_hand_model((dir / "absent.urdf").string());
    ADD_FAILURE();
  } catch (const HandModelError& e) {
    EXPECT_NE(std::string(e.what()).find("absent.urdf"), std::string::npos);
  }
}

}  // namespace
}  // namespace ijpf::sim
