// Goal paths (issue 5): sizes from geometry, the paper's heart sizes, the font, CSV input.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <fstream>

#include "ijpf/control/path.h"

namespace ijpf::control {
namespace {

TEST(Font, EveryGlyphIsOneHeightTallStartsAtTheOriginAndFitsItsCell) {
  const std::string chars = "ABCDEFGHIJKLMNOPQRSTUVWXYZ0123456789";
  for (char c : chars) {
    const Path p = text_path(std::string(1, c), 0.010);
    const Eigen::Vector2d e = extent_xy(p);
    EXPECT_NEAR(e.y(), 0.010, 1e-12) << c;              // every glyph spans its full height
    EXPECT_LE(e.x(), 0.010 * 4 / 6 + 1e-12) << c;        // within its 4 x 6 cell
    EXPECT_GE(p.size(), 2u) << c;
    EXPECT_EQ(p.front(), Eigen::Vector3d::Zero()) << c;
    for (const auto& q : p) EXPECT_EQ(q.z(), 0.0);
    EXPECT_TRUE(font_has(c) && font_has(static_cast<char>(std::tolower(c))));
  }
}

TEST(Font, LettersAreUprightAsTheCameraSeesThem) {
  // 'L' starts at its top left and goes down (+y in the camera image), then right.
  const Path l = text_path("L", 0.006);
  ASSERT_EQ(l.size(), 3u);
  EXPECT_TRUE(l[1].isApprox(Eigen::Vector3d(0, 0.006, 0)));
  EXPECT_TRUE(l[2].isApprox(Eigen::Vector3d(0.004, 0.006, 0)));
}

TEST(Font, TextIsSetLeftToRightWithTheLettersJoined) {
  // "ICRA": I starts at x = 1 of its cell, A ends at 4 of the fourth cell (advance 5): 18 units
  // of a sixth of the height.
  const Path p = text_path("ICRA", 0.012);
  EXPECT_NEAR(extent_xy(p).x(), 18 * 0.002, 1e-12);
  EXPECT_NEAR(extent_xy(p).y(), 0.012, 1e-12);
  // The bounding box's centre, from the start (an end of the I's stroke): half the width along,
  // half the height across.
  EXPECT_NEAR(centre_xy(p).x(), 9 * 0.002, 1e-12);
  EXPECT_NEAR(std::abs(centre_xy(p).y()), 0.006, 1e-12);
  EXPECT_THROW(text_path("I~", 0.01), PathError);
  EXPECT_THROW(text_path("I", 0.0), PathError);
  EXPECT_THROW(text_path("   ", 0.01), PathError);
}

TEST(Shapes, TheHeartsHaveThePapersSizes) {
  for (const auto& [w, h] : {std::pair{0.0054, 0.0052}, std::pair{0.0121, 0.0124}}) {
    const Path p = heart_path(w, h);
    const Eigen::Vector2d e = extent_xy(p);
    EXPECT_NEAR(e.x(), w, 1e-12);
    EXPECT_NEAR(e.y(), h, 1e-12);
    EXPECT_EQ(p.front(), Eigen::Vector3d::Zero());
    EXPECT_LT((p.back() - p.front()).norm(), 1e-12);  // closed
    // Symmetric about the vertical through the dip it starts at.
    double lo = 0, hi = 0;
    for (const auto& q : p) lo = std::min(lo, q.x()), hi = std::max(hi, q.x());
    EXPECT_NEAR(lo, -hi, 1e-12);
  }
}

TEST(Shapes, AStarsExtentFollowsFromItsTips) {
  // Five tips on a circle of radius R, one at the top: width 2 R sin 72, height R (1 + cos 36).
  const double d = 0.01, R = d / 2;
  const Path p = star_path(d);
  EXPECT_EQ(p.size(), 11u);
  const Eigen::Vector2d e = extent_xy(p);
  EXPECT_NEAR(e.x(), 2 * R * std::sin(72 * M_PI / 180), 1e-12);
  EXPECT_NEAR(e.y(), R * (1 + std::cos(36 * M_PI / 180)), 1e-12);
  EXPECT_THROW(star_path(d, 2), PathError);
}

TEST(Shapes, BrushingGoesBackAndForth) {
  const Path p = brush_path(0.008, 0.002, 3);
  EXPECT_EQ(p.size(), 7u);
  EXPECT_NEAR(extent_xy(p).x(), 0.008, 1e-12);
  EXPECT_NEAR(extent_xy(p).y(), 0.004, 1e-12);
  EXPECT_EQ(p.back(), Eigen::Vector3d(0, 0.004, 0));
}

TEST(Paths, ResamplingKeepsTheCornersAndTheLength) {
  const Path square = {{0, 0, 0}, {0.003, 0, 0}, {0.003, 0.003, 0}, {0, 0.003, 0}, {0, 0, 0}};
  const Path r = resample(square, 0.0007);
  double length = 0;
  for (std::size_t i = 1; i < r.size(); ++i) {
    EXPECT_LE((r[i] - r[i - 1]).norm(), 0.0007 + 1e-12);
    length += (r[i] - r[i - 1]).norm();
  }
  EXPECT_NEAR(length, 0.012, 1e-12);
  // 3 mm at <= 0.7 mm: 5 pieces per side, corners included.
  EXPECT_EQ(r.size(), 21u);
  for (const auto& corner : square) {
    bool found = false;
    for (const auto& q : r) found = found || (q - corner).norm() < 1e-15;
    EXPECT_TRUE(found);
  }
}

TEST(Paths, DistanceToThePolyline) {
  const Path l = {{0, 0, 0}, {0.01, 0, 0}, {0.01, 0.01, 0}};
  EXPECT_NEAR(distance_to_path(l, {0.005, 0.002, 0}), 0.002, 1e-15);
  EXPECT_NEAR(distance_to_path(l, {0.012, 0.005, 0.001}), std::hypot(0.002, 0.001), 1e-15);
  EXPECT_NEAR(distance_to_path(l, {-0.003, -0.004, 0}), 0.005, 1e-15);  // beyond the start
}

TEST(Paths, CsvInMillimetresRelativeToItsStart) {
  const std::string file = ::testing::TempDir() + "ijpf_path_" + std::to_string(getpid()) + ".csv";
  {
    std::ofstream out(file);
    out << "x_mm,y_mm,z_mm\n# a triangle\n1,1,0\n\n4,1,0.5\n1,5\n";
  }
  const Path p = csv_path(file);
  ASSERT_EQ(p.size(), 3u);
  EXPECT_TRUE(p[1].isApprox(Eigen::Vector3d(0.003, 0, 0.0005)));
  EXPECT_TRUE(p[2].isApprox(Eigen::Vector3d(0, 0.004, -0.0)));
  {
    std::ofstream out(file);
    out << "1,1\n2,nan\n";
  }
  try {
    csv_path(file);
    FAIL() << "a NaN was accepted";
  } catch (const PathError& e) {
    EXPECT_NE(std::string(e.what()).find(file + ":2:"), std::string::npos) << e.what();
  }
  std::remove(file.c_str());
  EXPECT_THROW(csv_path(file), PathError);  // missing file
}

}  // namespace
}  // namespace ijpf::control
