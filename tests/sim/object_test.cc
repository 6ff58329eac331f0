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
