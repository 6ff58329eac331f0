// The renderer (issue 4): its projection is the pinhole of hal::CameraIntrinsics exactly, and a
// tag drawn at a known pose is tracked to that pose. Label sim (OSMesa rendering).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <opencv2/imgproc.hpp>
#include <random>
#include <utility>

#include "ijpf/hal/tracker.h"
#include "ijpf/sim/renderer.h"

namespace ijpf::sim {
namespace {

// A disc parallel to the image plane projects to a circle centred on the projection of the
// disc's centre, whatever its place in the image: its image centroid must land there.
TEST(Renderer, ProjectsLikeThePinholeModel) {
  hal::CameraIntrinsics cam;
  cam.cx = 321.25;  // off-centre principal point, to catch a swapped or mirrored convention
  cam.cy = 236.75;
  cam.fx = 500.0;
  cam.fy = 480.0;
  Renderer renderer(1, 2);
  const Eigen::Isometry3d X_WC = Eigen::Isometry3d::Identity();
  for (const Eigen::Vector3d& p : {Eigen::Vector3d(0, 0, 0.1), Eigen::Vector3d(0.03, -0.02, 0.12),
                                  Eigen::Vector3d(-0.04, 0.025, 0.09), Eigen::Vector3d(0.05, 0.04, 0.15)}) {
    Drawable disc;
    disc.kind = Drawable::Kind::kCylinder;
    disc.X_WS.translation() = p;
    disc.size = Eigen::Vector3d(0.0015, 0.0015, 1e-6);
    disc.rgb = Eigen::Vector3f(1, 1, 1);
    const cv::Mat bgr = renderer.render({disc}, X_WC, cam);
    cv::Mat grey, f;
    cv::cvtColor(bgr, grey, cv::COLOR_BGR2GRAY);
    // The disc against the uniform background, weighted by what it adds (antialiased edges
    // carry their coverage). Small, so that the shading across it (light at the camera) shifts
    // the centroid by under 0.01 px.
    grey.convertTo(f, CV_64F);
    const double background = f.at<double>(0, 0);
    f = cv::max(f - background, 0.0);
    const cv::Moments mo = cv::moments(f);
    const Eigen::Vector2d centroid(mo.m10 / mo.m00, mo.m01 / mo.m00);
    const Eigen::Vector2d expected = cam.project(p);
    EXPECT_LT((centroid - expected).norm(), 0.05) << "disc at " << p.transpose() << ": centroid "
                                                  << centroid.transpose() << ", pinhole "
                                                  << expected.transpose();
    // And its radius in pixels is fx r / z.
    const double inside = f.at<double>(static_cast<int>(std::lround(expected.y())),
                                       static_cast<int>(std::lround(expected.x())));
    EXPECT_NEAR(std::sqrt(mo.m00 / inside / M_PI), std::sqrt(cam.fx * cam.fy) * 0.0015 / p.z(), 0.15);
  }
}

// Back faces are culled, so every face of every mesh must be wound to face out: seen from
// outside along each axis, each side of a box, a cylinder and a sphere shows the shape's colour
// at its middle (a face wound inward would be culled and show the background through the shape).
TEST(Renderer, EverySideOfEveryShapeIsSeenFromOutside) {
  const hal::CameraIntrinsics cam;
  Renderer renderer(1, 2);
  for (const Drawable::Kind kind : {Drawable::Kind::kBox, Drawable::Kind::kCylinder, Drawable::Kind::kSphere}) {
    Drawable d;
    d.kind = kind;
    d.size = kind == Drawable::Kind::kBox ? Eigen::Vector3d(0.02, 0.03, 0.04) : Eigen::Vector3d(0.015, 0.015, 0.04);
    d.rgb = Eigen::Vector3f(0.9f, 0.2f, 0.2f);
    for (int axis = 0; axis < 3; ++axis)
      for (const double side : {-1.0, 1.0}) {
        Eigen::Vector3d eye = Eigen::Vector3d::Zero();
        eye[axis] = 0.12 * side;
        const Eigen::Vector3d up = axis == 2 ? Eigen::Vector3d::UnitX() : Eigen::Vector3d::UnitZ();
        const cv::Mat img = renderer.render({d}, look_at(eye, Eigen::Vector3d::Zero(), up), cam);
        const cv::Vec3b centre = img.at<cv::Vec3b>(cam.height / 2, cam.width / 2);
        // Lit red (BGR), against the grey-blue background.
        EXPECT_GT(centre[2], 2 * centre[0]) << "kind " << static_cast<int>(kind) << ", seen from axis " << axis
                                            << " side " << side << ": " << centre;
      }
  }
}

// Random tag poses in the working volume: 60 to 150 mm in front of the camera, anywhere the whole
// tag is in view, tilted up to 35 degrees. Returns the camera-frame pose of the tag.
Eigen::Isometry3d random_tag_pose(std::mt19937_64& gen, const hal::CameraIntrinsics& cam,
                                  double tag_size) {
  std::uniform_real_distribution<double> u(0.0, 1.0);
  for (;;) {
    const double z = 0.06 + 0.09 * u(gen);
    const double x = (2 * u(gen) - 1) * 0.5 * z * cam.width / cam.fx * 0.8;
    const double y = (2 * u(gen) - 1) * 0.5 * z * cam.height / cam.fy * 0.8;
    // Tilt: the tag's normal within 35 degrees of facing the camera, any spin about it.
    const double tilt = std::acos(1 - u(gen) * (1 - std::cos(35 * M_PI / 180)));
    const double azimuth = 2 * M_PI * u(gen), spin = 2 * M_PI * u(gen);
    Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
    X.linear() = (Eigen::AngleAxisd(azimuth, Eigen::Vector3d::UnitZ()) *
                  Eigen::AngleAxisd(tilt, Eigen::Vector3d::UnitX()) *
                  Eigen::AngleAxisd(-azimuth, Eigen::Vector3d::UnitZ()) *
                  Eigen::AngleAxisd(spin, Eigen::Vector3d::UnitZ()))
                     .toRotationMatrix();
    X.translation() = Eigen::Vector3d(x, y, z);
    bool inside = true;
    const double h = 0.5 * tag_size * 10 / 8;
    for (const Eigen::Vector3d& c : {Eigen::Vector3d(-h, -h, 0), Eigen::Vector3d(h, -h, 0),
                                    Eigen::Vector3d(h, h, 0), Eigen::Vector3d(-h, h, 0)}) {
      const Eigen::Vector2d px = cam.project(X * c);
      inside = inside && px.x() > 2 && px.y() > 2 && px.x() < cam.width - 3 && px.y() < cam.height - 3;
    }
    if (inside) return X;
  }
}

// A tag at X_CT on a white card `card` wide (as printed: a white margin around its border).
std::vector<Drawable> printed_tag(const Eigen::Isometry3d& X_CT, double tag_size, int id, double card) {
  Drawable c;
  c.kind = Drawable::Kind::kBox;
  c.X_WS = X_CT * Eigen::Translation3d(0, 0, 0.0005);
  c.size = Eigen::Vector3d(card, card, 0.0008);
  c.rgb = Eigen::Vector3f(0.9f, 0.9f, 0.9f);
  Drawable tag;
  tag.kind = Drawable::Kind::kTag;
  tag.X_WS = X_CT;
  tag.size = Eigen::Vector3d::Constant(tag_size);
  tag.tag_id = id;
  return {c, tag};
}

double percentile(std::vector<double> v, double p) {
  std::sort(v.begin(), v.end());
  return v[static_cast<std::size_t>(std::min<double>(v.size() - 1, std::floor(p * v.size())))];
}

// Issue 4, acceptance 1: 200 seeded poses with pixel noise on (2 grey levels, as a webcam in
// good light): median error at most 0.1 mm and 0.2 degrees, 95th percentile at most 0.3 mm and
// 1 degree, and no flipped pose accepted.
TEST(Tracker, AccurateOnRenderedTagsWithNoise) {
  const hal::CameraIntrinsics cam;
  hal::TrackerSettings ts;
  ts.tag_id = 3;
  ts.tag_size = 0.02;
  const hal::TagTracker tracker(cam, ts);
  Renderer renderer(7, 2);
  ImageEffects fx;
  fx.pixel_noise = 2.0;
  std::mt19937_64 gen(2026);
  std::vector<double> pos_mm, rot_deg;
  int found = 0, ambiguous = 0, flipped = 0;
  for (int k = 0; k < 200; ++k) {
    const Eigen::Isometry3d X_CT = random_tag_pose(gen, cam, ts.tag_size);
    const cv::Mat img = renderer.render(printed_tag(X_CT, ts.tag_size, ts.tag_id, 0.03),
                                        Eigen::Isometry3d::Identity(), cam, fx);
    const hal::TrackResult r = tracker.track(img);
    if (r.status == hal::TrackStatus::kAmbiguous) ++ambiguous;
    if (!r.ok()) {
      std::printf("pose %d at %.0f mm, tilt %.0f deg: %s (%s)\n", k, 1e3 * X_CT.translation().z(),
                  std::acos(X_CT.linear()(2, 2)) * 180 / M_PI, hal::to_string(r.status), r.reason.c_str());
      continue;
    }
    ++found;
    const double e_pos = 1e3 * (r.X_CT.translation() - X_CT.translation()).norm();
    const double e_rot = Eigen::AngleAxisd(X_CT.linear().transpose() * r.X_CT.linear()).angle() * 180 / M_PI;
    if (e_rot > 5.0) ++flipped;
    pos_mm.push_back(e_pos);
    rot_deg.push_back(e_rot);
  }
  ASSERT_GT(found, 0);
  const double pm = percentile(pos_mm, 0.5), p95 = percentile(pos_mm, 0.95);
  const double rm = percentile(rot_deg, 0.5), r95 = percentile(rot_deg, 0.95);
  std::printf("tracked %d of 200 (%d ambiguous): position median %.3f mm, p95 %.3f mm; rotation "
              "median %.3f deg, p95 %.3f deg; %d flipped\n",
              found, ambiguous, pm, p95, rm, r95, flipped);
  EXPECT_EQ(flipped, 0);
  EXPECT_GE(found, 190);
  EXPECT_LE(pm, 0.1);
  EXPECT_LE(p95, 0.3);
  EXPECT_LE(rm, 0.2);
  EXPECT_LE(r95, 1.0);
}

// Where the flip is likely: a small tag (10 mm) far away (130 to 150 mm), tilted 3 to 25 degrees,
// heavy noise (6 grey levels) and some blur. Whatever the tracker accepts must be the true pose,
// not its mirror image: the rest are `ambiguous`, `rejected` or `lost`.
TEST(Tracker, NeverAcceptsAFlippedPose) {
  const hal::CameraIntrinsics cam;
  hal::TrackerSettings ts;
  ts.tag_id = 9;
  ts.tag_size = 0.01;
  const hal::TagTracker tracker(cam, ts);
  Renderer renderer(21, 2);
  ImageEffects fx;
  fx.pixel_noise = 6.0;
  fx.blur_sigma = 0.7;
  std::mt19937_64 gen(77);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  int accepted = 0, flipped = 0, ambiguous = 0, midpoints = 0;
  double worst = 0;
  for (int k = 0; k < 150; ++k) {
    const double z = 0.13 + 0.02 * u(gen), tilt = (3 + 22 * u(gen)) * M_PI / 180;
    Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
    X.linear() = (Eigen::AngleAxisd(2 * M_PI * u(gen), Eigen::Vector3d::UnitZ()) *
                  Eigen::AngleAxisd(tilt, Eigen::Vector3d::UnitX()))
                     .toRotationMatrix();
    X.translation() = Eigen::Vector3d((u(gen) - 0.5) * 0.08, (u(gen) - 0.5) * 0.06, z);
    const hal::TrackResult r = tracker.track(
        renderer.render(printed_tag(X, ts.tag_size, ts.tag_id, 0.016), Eigen::Isometry3d::Identity(), cam, fx));
    ambiguous += r.status == hal::TrackStatus::kAmbiguous;
    if (!r.ok()) continue;
    ++accepted;
    midpoints += r.rotation_uncertainty > 0;
    // The mirror pose is about twice the tilt away from the truth; the midpoint of the two at
    // most half their separation (<= 5 degrees).
    const double e = Eigen::AngleAxisd(X.linear().transpose() * r.X_CT.linear()).angle() * 180 / M_PI;
    worst = std::max(worst, e);
    flipped += e > std::max(5.0, tilt * 180 / M_PI);
  }
  std::printf("accepted %d of 150 (%d as the midpoint of two), %d ambiguous, worst rotation error %.2f deg, "
              "%d flipped\n", accepted, midpoints, ambiguous, worst, flipped);
  EXPECT_EQ(flipped, 0);
  EXPECT_GT(accepted, 100);
}

// The flip test's geometry. Two planar solutions tilted +-7 degrees about the tag's x axis
// (14 degrees apart) with the same tag centre, the second reprojecting 2.7 times worse (under
// the 3x that tells them apart): no pose by default; a position-only caller gets their midpoint,
// the face-on pose at the same centre, 7 degrees from either. With the POM 30 mm behind the tag
// the two put it 2 * 30 * sin 7 = 7.3 mm apart: no position either.
TEST(Tracker, FlipMidpointForPositionOnlyCallers) {
  auto pose = [](double tilt_deg) {
    Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
    X.linear() = (Eigen::AngleAxisd(0.4, Eigen::Vector3d::UnitZ()) *
                  Eigen::AngleAxisd(tilt_deg * M_PI / 180, Eigen::Vector3d::UnitX())).toRotationMatrix();
    X.translation() = Eigen::Vector3d(0.01, -0.005, 0.08);
    return X;
  };
  const Eigen::Isometry3d X0 = pose(7), X1 = pose(-7), face_on = pose(0);
  auto resolve = [&](const hal::TrackerSettings& s, double e1, Eigen::Isometry3d* X, hal::TrackResult* r) {
    *X = X0;
    r->reprojection_px = 0.15;
    r->status = hal::TrackStatus::kOk;
    return hal::resolve_flip(s, e1, X1, X, r);
  };
  hal::TrackerSettings s;
  Eigen::Isometry3d X;
  hal::TrackResult r;
  EXPECT_FALSE(resolve(s, 0.405, &X, &r));
  EXPECT_EQ(r.status, hal::TrackStatus::kAmbiguous);
  EXPECT_NEAR(r.ambiguity_ratio, 2.7, 1e-9);

  s.position_only = true;
  r = {};
  ASSERT_TRUE(resolve(s, 0.405, &X, &r));
  EXPECT_LT((X.translation() - face_on.translation()).norm(), 1e-12);
  EXPECT_LT(Eigen::AngleAxisd(X.linear().transpose() * face_on.linear()).angle(), 1e-9);
  EXPECT_NEAR(r.rotation_uncertainty, 7 * M_PI / 180, 1e-9);

  s.X_TP.translation() = Eigen::Vector3d(0, 0, 0.03);
  r = {};
  EXPECT_FALSE(resolve(s, 0.405, &X, &r));
  EXPECT_EQ(r.status, hal::TrackStatus::kAmbiguous);

  // Told apart (the other 3.3 times worse): the best pose, untouched, in either mode.
  r = {};
  ASSERT_TRUE(resolve(s, 0.5, &X, &r));
  EXPECT_TRUE(X.isApprox(X0));
  EXPECT_EQ(r.rotation_uncertainty, 0.0);
}

// Tracker settings for tag 3, 15 mm: searching around the last find first, and whole images only.
std::pair<hal::TrackerSettings, hal::TrackerSettings> near_and_whole() {
  hal::TrackerSettings near;
  near.tag_id = 3;
  near.tag_size = 0.015;
  hal::TrackerSettings whole = near;
  whole.search_near_last = false;
  return {near, whole};
}

// Issue 15: the search around the last find. A tag moving 0.3 mm a frame, as the POM does in a
// control step, is found in the region around its last find, at the pose the whole frame's search
// gives (to a thousandth of a pixel); after a jump across the image, or a frame without the tag, the whole frame is searched
// and the tag found there.
TEST(Tracker, SearchNearTheLastFindGivesTheWholeFramesPose) {
  const hal::CameraIntrinsics cam;
  const auto [near, whole] = near_and_whole();
  const hal::TagTracker near_tracker(cam, near), whole_tracker(cam, whole);
  Renderer renderer(5, 2);
  ImageEffects fx;
  fx.pixel_noise = 2.0;
  Eigen::Isometry3d X_CT = Eigen::Isometry3d::Identity();
  X_CT.linear() = Eigen::AngleAxisd(0.4, Eigen::Vector3d(1, 0.5, 0).normalized()).toRotationMatrix();
  X_CT.translation() = Eigen::Vector3d(-0.02, -0.012, 0.085);
  int near_finds = 0;
  for (int k = 0; k < 40; ++k) {
    bool expect_near = k > 0;
    if (k == 20) {  // across the image: far outside the region around the last find
      X_CT.translation() = Eigen::Vector3d(0.022, 0.014, 0.09);
      expect_near = false;
    }
    X_CT.translation() += Eigen::Vector3d(0.0003, 0.0002, 0.0001);
    const bool hidden = k == 30;  // a frame without the tag: the next one searches the whole frame
    if (k == 31) expect_near = false;
    const cv::Mat img = renderer.render(hidden ? std::vector<Drawable>{} : printed_tag(X_CT, 0.015, 3, 0.022),
                                        Eigen::Isometry3d::Identity(), cam, fx);
    const hal::TrackResult a = near_tracker.track(img), b = whole_tracker.track(img);
    ASSERT_EQ(a.status, b.status) << "frame " << k << ": " << a.reason << " / " << b.reason;
    EXPECT_FALSE(b.found_near_last);
    if (hidden) {
      EXPECT_EQ(a.status, hal::TrackStatus::kLost);
      continue;
    }
    ASSERT_TRUE(a.ok()) << "frame " << k << ": " << a.reason;
    EXPECT_EQ(a.found_near_last, expect_near) << "frame " << k;
    near_finds += a.found_near_last;
    // AprilTag blurs and refines from the pixels it is given: at the region's borders those
    // differ from the whole frame's, and the corners by a few ten-thousandths of a pixel (0.0004
    // px at most here); against the tracker's own error (a hundredth of a millimetre) nothing.
    for (int i = 0; i < 4; ++i)
      EXPECT_LT((a.corners[i] - b.corners[i]).norm(), 0.005) << "frame " << k << ", corner " << i;
    EXPECT_LT((a.X_CT.translation() - b.X_CT.translation()).norm(), 1e-6) << "frame " << k;
  }
  EXPECT_EQ(near_finds, 36);  // every frame but the first, the jump, the hidden one and the next
}

// A tag that the search region's edge cuts through its white ring (its black square still inside)
// is not taken from the region, where AprilTag's and the tracker's edge fits run out of pixels:
// the whole image gives it, exactly as a tracker without the region search finds it.
TEST(Tracker, ATagCutByTheSearchRegionsEdgeIsTakenFromTheWholeImage) {
  const hal::CameraIntrinsics cam;
  const auto [near, whole] = near_and_whole();
  Renderer renderer(5, 2);
  Eigen::Isometry3d X_CT = Eigen::Isometry3d::Identity();
  X_CT.translation() = Eigen::Vector3d(-0.01, 0.0, 0.085);
  // The tag's black square is 87 px across here, the region's margin half of that: moved by 0.45
  // of a tag width, the square's edge is a few pixels inside the region, its white ring across it.
  for (const double shift : {0.40, 0.45, 0.48}) {
    const hal::TagTracker near_tracker(cam, near), whole_tracker(cam, whole);
    ASSERT_TRUE(near_tracker.track(renderer.render(printed_tag(X_CT, 0.015, 3, 0.022), Eigen::Isometry3d::Identity(), cam)).ok());
    Eigen::Isometry3d moved = X_CT;
    moved.translation().x() += shift * 0.015;
    const cv::Mat img = renderer.render(printed_tag(moved, 0.015, 3, 0.022), Eigen::Isometry3d::Identity(), cam);
    const hal::TrackResult a = near_tracker.track(img), b = whole_tracker.track(img);
    ASSERT_TRUE(b.ok()) << b.reason;
    ASSERT_TRUE(a.ok()) << "shift " << shift << ": " << a.reason;
    EXPECT_FALSE(a.found_near_last) << "shift " << shift;
    // The same pixels searched the same way: the same corners (the region's search blurred its
    // pixels in place, and they are made again before the whole image is searched).
    for (int i = 0; i < 4; ++i) EXPECT_EQ(a.corners[i], b.corners[i]) << "shift " << shift << ", corner " << i;
  }
}

// A window read out (issue 15): the twin renders just the tracker's region, with the projection
// shifted by whole pixels. Its pixels are the whole frame's but for round-off (llvmpipe snaps
// the shifted window coordinates to its subpixel grid and interpolates from them), the blur is
// taken from beyond the window's edge, and outside it the image is black. The noise is drawn for the window alone: a fresh draw of the same distribution.
TEST(Renderer, AWindowHasTheWholeFramesPixelsAndBlackAroundThem) {
  const hal::CameraIntrinsics cam;
  Eigen::Isometry3d X_CT = Eigen::Isometry3d::Identity();
  X_CT.linear() = Eigen::AngleAxisd(0.4, Eigen::Vector3d(1, 0.5, 0).normalized()).toRotationMatrix();
  X_CT.translation() = Eigen::Vector3d(-0.01, 0.008, 0.08);
  std::vector<Drawable> scene = printed_tag(X_CT, 0.015, 3, 0.022);
  Drawable rod;  // something behind it, across the window's edges
  rod.kind = Drawable::Kind::kCylinder;
  rod.X_WS.linear() = Eigen::AngleAxisd(M_PI / 2, Eigen::Vector3d::UnitY()).toRotationMatrix();
  rod.X_WS.translation() = Eigen::Vector3d(0, 0.01, 0.1);
  rod.size = Eigen::Vector3d(0.006, 0.006, 0.2);
  rod.rgb = Eigen::Vector3f(0.9f, 0.7f, 0.1f);
  scene.push_back(rod);
  Renderer renderer(3, 2);
  ImageEffects blurred;
  blurred.blur_sigma = 0.8;
  for (const ImageEffects& fx : {ImageEffects{}, blurred}) {
    const cv::Mat whole = renderer.render(scene, Eigen::Isometry3d::Identity(), cam, fx);
    // Inside, across an edge of the image, and clipped by it.
    for (const cv::Rect& w : {cv::Rect(200, 180, 160, 140), cv::Rect(0, 250, 300, 230), cv::Rect(500, -20, 300, 100)}) {
      const cv::Mat part = renderer.render(scene, Eigen::Isometry3d::Identity(), cam, fx, w);
      ASSERT_EQ(part.size(), whole.size());
      ASSERT_EQ(part.type(), whole.type());
      const cv::Rect in = w & cv::Rect(0, 0, cam.width, cam.height);
      cv::Mat diff;
      cv::absdiff(part(in), whole(in), diff);
      // Shading differs by a grey level here and there (attributes are interpolated from the
      // shifted window coordinates), an edge pixel by up to a quarter of its contrast where one
      // of its four samples changes side.
      EXPECT_LE(cv::mean(diff.reshape(1))[0], 0.2) << "window " << w << ", blur " << fx.blur_sigma;
      EXPECT_LE(cv::countNonZero(diff.reshape(1) > 3), static_cast<int>(0.001 * diff.total() * 3))
          << "window " << w << ", blur " << fx.blur_sigma;
      cv::Mat outside = part.clone();
      outside(in).setTo(cv::Scalar::all(0));
      EXPECT_EQ(cv::countNonZero(outside.reshape(1)), 0) << "window " << w;
    }
  }
  ImageEffects noisy;
  noisy.pixel_noise = 4.0;
  const cv::Mat clean = renderer.render(scene, Eigen::Isometry3d::Identity(), cam);
  const cv::Rect w(100, 100, 400, 300);
  const cv::Mat part = renderer.render(scene, Eigen::Isometry3d::Identity(), cam, noisy, w);
  cv::Mat d;
  cv::subtract(part(w), clean(w), d, cv::noArray(), CV_64F);
  cv::Scalar mean, std;
  cv::meanStdDev(d.reshape(1), mean, std);
  // Rounding to whole grey levels adds 1/12 of a level's variance; the clamp at 0 and 255 bites
  // only on the tag's black and white, a small share of the window.
  EXPECT_NEAR(mean[0], 0.0, 0.1);
  EXPECT_NEAR(std[0], std::sqrt(16.0 + 1.0 / 12), 0.25);
  EXPECT_THROW(renderer.render(scene, Eigen::Isometry3d::Identity(), cam, noisy, cv::Rect(700, 10, 50, 50)),
               std::invalid_argument);
}

// The renderer keeps its framebuffers between frames (OSMesa would otherwise make one anew at
// each change of size): a whole frame in one, windows in the top-left corner of another that
// grows to the largest window. What a frame shows is then its own scene alone, whatever was drawn
// before: a window drawn after a larger one and after whole frames has its own pixels (to the
// round-off of the test above), an empty scene's window is the background in every pixel, and a
// whole frame is the same bytes before and after windows of every size.
TEST(Renderer, AFrameShowsNothingOfTheFramesDrawnBeforeIt) {
  const hal::CameraIntrinsics cam;
  Eigen::Isometry3d X_CT = Eigen::Isometry3d::Identity();
  X_CT.linear() = Eigen::AngleAxisd(0.3, Eigen::Vector3d(0.5, 1, 0).normalized()).toRotationMatrix();
  X_CT.translation() = Eigen::Vector3d(0.004, -0.006, 0.07);
  const std::vector<Drawable> scene = printed_tag(X_CT, 0.015, 7, 0.022);
  Renderer renderer(5, 2);
  const cv::Mat whole_first = renderer.render(scene, Eigen::Isometry3d::Identity(), cam);
  // The small window first in a framebuffer made for it; after the large one and a whole frame,
  // in the corner of the medium one's framebuffer (more than half of which it covers, so that
  // framebuffer is kept for it).
  const cv::Rect small(250, 170, 150, 120), medium(230, 150, 180, 150), large(60, 40, 520, 400);
  const cv::Mat small_first = renderer.render(scene, Eigen::Isometry3d::Identity(), cam, {}, small);
  renderer.render(scene, Eigen::Isometry3d::Identity(), cam, {}, large);
  renderer.render(scene, Eigen::Isometry3d::Identity(), cam);
  renderer.render(scene, Eigen::Isometry3d::Identity(), cam, {}, medium);
  const cv::Mat small_again = renderer.render(scene, Eigen::Isometry3d::Identity(), cam, {}, small);
  cv::Mat diff;
  cv::absdiff(small_again(small), small_first(small), diff);
  EXPECT_LE(cv::mean(diff.reshape(1))[0], 0.2);
  EXPECT_LE(cv::countNonZero(diff.reshape(1) > 3), static_cast<int>(0.001 * diff.total() * 3));
  // Nothing in view: the background's colour, the same in every pixel of a whole frame.
  const cv::Mat empty_whole = renderer.render({}, Eigen::Isometry3d::Identity(), cam);
  const cv::Vec3b background = empty_whole.at<cv::Vec3b>(0, 0);
  const cv::Mat uniform(empty_whole.size(), CV_8UC3, cv::Scalar(background[0], background[1], background[2]));
  cv::Mat other;
  cv::compare(empty_whole.reshape(1), uniform.reshape(1), other, cv::CMP_NE);
  ASSERT_EQ(cv::countNonZero(other), 0);
  renderer.render(scene, Eigen::Isometry3d::Identity(), cam, {}, large);
  for (const cv::Rect& w : {small, large, cv::Rect(0, 0, 640, 200)}) {
    const cv::Mat empty = renderer.render({}, Eigen::Isometry3d::Identity(), cam, {}, w);
    cv::compare(empty(w).reshape(1), empty_whole(w).reshape(1), other, cv::CMP_NE);
    EXPECT_EQ(cv::countNonZero(other), 0) << "window " << w;
  }
  const cv::Mat whole_again = renderer.render(scene, Eigen::Isometry3d::Identity(), cam);
  cv::compare(whole_again.reshape(1), whole_first.reshape(1), other, cv::CMP_NE);
  EXPECT_EQ(cv::countNonZero(other), 0);
}

// The tracker on the window it asked for: the same corners as on whole frames; when the tag has
// left the window it is lost there (nothing is made of the black around it), and the whole
// frame's search finds it again, as HandLoop's windowed reads do.
TEST(Tracker, AWindowReadOutGivesTheWholeFramesCorners) {
  const hal::CameraIntrinsics cam;
  hal::TrackerSettings ts;
  ts.tag_id = 3;
  ts.tag_size = 0.015;
  const hal::TagTracker windowed(cam, ts), whole(cam, ts);
  Renderer renderer(5, 2);
  Eigen::Isometry3d X_CT = Eigen::Isometry3d::Identity();
  X_CT.linear() = Eigen::AngleAxisd(0.4, Eigen::Vector3d(1, 0.5, 0).normalized()).toRotationMatrix();
  X_CT.translation() = Eigen::Vector3d(-0.02, -0.012, 0.085);
  int windows = 0, misses = 0;
  for (int k = 0; k < 30; ++k) {
    X_CT.translation() += Eigen::Vector3d(0.0003, 0.0002, 0.0001);
    if (k == 15) X_CT.translation() = Eigen::Vector3d(0.022, 0.014, 0.09);  // far outside the window
    const std::vector<Drawable> scene = printed_tag(X_CT, 0.015, 3, 0.022);
    const cv::Mat full = renderer.render(scene, Eigen::Isometry3d::Identity(), cam);
    const hal::TrackResult b = whole.track(full);
    ASSERT_TRUE(b.ok()) << "frame " << k << ": " << b.reason;
    const cv::Rect w = windowed.search_region();
    ASSERT_EQ(w.empty(), k == 0) << "frame " << k;  // a window from the first find on
    hal::TrackResult a;
    if (!w.empty()) {
      ++windows;
      a = windowed.track_window(renderer.render(scene, Eigen::Isometry3d::Identity(), cam, {}, w), w);
      if (k == 15) {
        EXPECT_EQ(a.status, hal::TrackStatus::kLost);
        EXPECT_FALSE(a.has_corners);
        EXPECT_NE(a.reason.find("window"), std::string::npos) << a.reason;
        ++misses;
      }
    }
    if (w.empty() || !a.has_corners) a = windowed.track(full);
    ASSERT_TRUE(a.ok()) << "frame " << k << ": " << a.reason;
    for (int i = 0; i < 4; ++i)
      EXPECT_LT((a.corners[i] - b.corners[i]).norm(), 0.02) << "frame " << k << ", corner " << i;
    EXPECT_LT((a.X_CP.translation() - b.X_CP.translation()).norm(), 5e-6) << "frame " << k;
  }
  EXPECT_EQ(windows, 29);
  EXPECT_EQ(misses, 1);
}

}  // namespace
}  // namespace ijpf::sim
