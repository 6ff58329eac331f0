// The paper's eight objects load with their tags; bad object files are named in one line.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "ijpf/sim/object_model.h"

namespace ijpf::sim {
namespace {

namespace fs = std::filesystem;
const std::string kObjects = IJPF_SOURCE_DIR "/urdf/objects/";

TEST(Objects, AllEightLoadWithDistinctTags) {
  const char* names[] = {"yellow_cylinder", "blue_oval", "red_hexagon", "white_cuboid",
                         "blue_prism", "yellow_pear", "brush", "green_cube"};
  std::vector<int> ids;
  for (const char* n : names) {
    const ObjectModel o = load_object_model(kObjects + n + ".urdf");
    EXPECT_EQ(o.name, n);
    EXPECT_GT(o.link.mass, 0.0);
    EXPECT_FALSE(o.link.shapes.empty());
    EXPECT_GT(o.tag_size, 0.0);
    EXPECT_LT(o.X_OT.translation().z(), 0.0) << n;  // on the face toward the palm
    ids.push_back(o.tag_id);
  }
  std::sort(ids.begin(), ids.end());
  EXPECT_EQ(std::unique(ids.begin(), ids.end()), ids.end());
}

// Paper, section IV-B: the pear's tag centre is 17 mm from its centre along the long axis.
TEST(Objects, PearTagIsSeventeenMillimetresOffCentre) {
  const ObjectModel o = load_object_model(kObjects + "yellow_pear.urdf");
  EXPECT_NEAR(o.X_OT.translation().x(), 0.017, 1e-12);
  EXPECT_NEAR(o.X_OT.translation().y(), 0.0, 1e-12);
}

// The joined pear's waist box and neck cylinder are one convex shape in the twin, its body is
// not; the Table II pear keeps the three shapes.
TEST(Objects, TheJoinedPearJoinsItsWaistAndNeck) {
  const ObjectModel o = load_object_model(kObjects + "yellow_pear_joined.urdf");
  ASSERT_EQ(o.link.shapes.size(), 3u);
  for (const CollisionShape& s : o.link.shapes)
    EXPECT_EQ(s.convex_union, s.name == "body" ? -1 : 0) << s.name;
  for (const CollisionShape& s : load_object_model(kObjects + "yellow_pear.urdf").link.shapes)
    EXPECT_EQ(s.convex_union, -1) << s.name;
}

CollisionShape box(Eigen::Vector3d size, Eigen::Vector3d at) {
  CollisionShape s;
  s.kind = CollisionShape::Kind::kBox;
  s.size = size;
  s.X_LS.translation() = at;
  return s;
}

TEST(Objects, DistanceOutsideAShapeIsFromGeometry) {
  // A 20 x 10 x 4 mm box turned 90 degrees about z and moved: its x extent is along y.
  CollisionShape b = box({0.020, 0.010, 0.004}, {0.1, 0.2, 0.3});
  b.X_LS.linear() = Eigen::AngleAxisd(M_PI / 2, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  const Eigen::Vector3d c(0.1, 0.2, 0.3);
  EXPECT_NEAR(distance_outside(b, c + Eigen::Vector3d(0.0, 0.013, 0.0)), 0.003, 1e-12);
  EXPECT_NEAR(distance_outside(b, c + Eigen::Vector3d(0.008, 0.0, 0.0)), 0.003, 1e-12);
  EXPECT_NEAR(distance_outside(b, c + Eigen::Vector3d(0.008, 0.014, 0.0)), 0.005, 1e-12);  // 3-4-5 off an edge
  EXPECT_EQ(distance_outside(b, c + Eigen::Vector3d(0.004, 0.009, 0.001)), 0.0);
  CollisionShape cyl;  // radius 5 mm, 10 mm long along the link's x
  cyl.kind = CollisionShape::Kind::kCylinder;
  cyl.size = Eigen::Vector3d(0.005, 0.005, 0.010);
  cyl.X_LS.linear() = Eigen::AngleAxisd(M_PI / 2, Eigen::Vector3d::UnitY()).toRotationMatrix();
  EXPECT_NEAR(distance_outside(cyl, Eigen::Vector3d(0.0, 0.0042, 0.0056)), 0.002, 1e-12);  // 7 mm from the axis
  EXPECT_NEAR(distance_outside(cyl, Eigen::Vector3d(0.008, 0.0, 0.009)), 0.005, 1e-12);   // 3 past the end, 4 out
  EXPECT_EQ(distance_outside(cyl, Eigen::Vector3d(0.0049, 0.003, 0.003)), 0.0);
  CollisionShape sph;
  sph.kind = CollisionShape::Kind::kSphere;
  sph.size = Eigen::Vector3d::Constant(0.002);
  EXPECT_NEAR(distance_outside(sph, Eigen::Vector3d(0.003, 0.004, 0.0)), 0.003, 1e-12);
}

TEST(Objects, ConvexityGapIsFromGeometry) {
  const ObjectModel o = load_object_model(kObjects + "yellow_pear.urdf");
  auto named = [&](const std::string& a, const std::string& b) {
    std::vector<CollisionShape> out;
    for (const CollisionShape& s : o.link.shapes)
      if (s.name == a || s.name == b) out.push_back(s);
    return out;
  };
  // A box with a round end: convex.
  EXPECT_LT(convexity_gap(named("waist", "neck")).distance, 1e-12);
  // The body is wider than the box: the line from its tangent point (-7.29, 18.63) mm to the
  // box's corner (16, 14) mm passes at most 2.621 mm outside both (from the circle and the box).
  const ConvexityGap dent = convexity_gap(named("body", "waist"));
  EXPECT_GT(dent.distance, 0.001);
  EXPECT_LE(dent.distance, 0.002621);
  EXPECT_GT(std::abs(dent.point.y()), 0.014);
  // Two boxes that overlap into one box: convex.
  EXPECT_LT(convexity_gap({box({0.02, 0.01, 0.01}, {0.01, 0, 0}), box({0.02, 0.01, 0.01}, {0.02, 0, 0})}).distance, 1e-12);
  // An L of two 20 x 10 x 10 mm boxes: the hull adds the triangle (20, 10), (10, 20), (10, 10)
  // mm, whose point (15, 15) is 5 mm outside both.
  const ConvexityGap l = convexity_gap({box({0.02, 0.01, 0.01}, {0.01, 0.005, 0.005}),
                                        box({0.01, 0.02, 0.01}, {0.005, 0.01, 0.005})});
  EXPECT_NEAR(l.distance, 0.005, 1e-12);
  EXPECT_NEAR((l.point - Eigen::Vector3d(0.015, 0.015, l.point.z())).norm(), 0.0, 1e-12);
  // A sphere inside a box; two spheres apart.
  CollisionShape s1;
  s1.kind = CollisionShape::Kind::kSphere;
  s1.size = Eigen::Vector3d::Constant(0.004);
  CollisionShape s2 = s1;
  s2.X_LS.translation() = Eigen::Vector3d(0.010, 0, 0);
  EXPECT_LT(convexity_gap({box({0.01, 0.01, 0.01}, {0, 0, 0}), s1}).distance, 1e-12);
  EXPECT_GT(convexity_gap({s1, s2}).distance, 0.001);
}

TEST(Objects, BadFilesAreNamed) {
  const fs::path dir = fs::temp_directory_path() / ("ijpf_object_test_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  std::ifstream in(kObjects + "green_cube.urdf");
  const std::string good((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  auto expect_error = [&](std::string text, const std::string& from, const std::string& to,
                          const std::string& what) {
    text.replace(text.find(from), from.size(), to);
    const std::string path = (dir / "object.urdf").string();
    std::ofstream(path) << text;
    try {
      load_object_model(path);
      ADD_FAILURE() << what;
    } catch (const HandModelError& e) {
      EXPECT_NE(std::string(e.what()).find(path), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find(what), std::string::npos) << e.what();
    }
  };
  expect_error(good, R"(<mass value="0.04"/>)", R"(<mass value="0"/>)", "must be > 0");
  expect_error(good, "<ijpf:pom", "<ijpf:notpom", "no <ijpf:pom>");
  expect_error(good, R"(tag_id="7")", R"(tag_id="1000")", "tag_id");
  // A <ijpf:convex_union> names two to four collisions of the link, each once, whose union is
  // convex.
  std::ifstream pin(kObjects + "yellow_pear_joined.urdf");
  const std::string pear((std::istreambuf_iterator<char>(pin)), std::istreambuf_iterator<char>());
  const std::string joined = R"(collisions="waist neck")";
  expect_error(pear, joined, R"(collisions="waist")", "two to four");
  expect_error(pear, joined, R"(collisions="waist neck body a b")", "two to four");
  expect_error(pear, joined, R"(collisions="waist nose")", R"(no <collision name="nose">)");
  expect_error(pear, joined, R"(collisions="waist waist")", "named twice");
  expect_error(pear, joined, R"(collisions="waist body")", "is not convex");
  expect_error(pear, R"(<collision name="body">)", R"(<collision name="neck">)", "two <collision> elements are named 'neck'");
  try {
    load_object_model((dir / "absent.urdf").string());
    ADD_FAILURE();
  } catch (const HandModelError& e) {
    EXPECT_NE(std::string(e.what()).find("absent.urdf"), std::string::npos);
  }
  fs::remove_all(dir);
}

}  // namespace
}  // namespace ijpf::sim
