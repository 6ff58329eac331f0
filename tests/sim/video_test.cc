// A tracking video written headless (issue 4, acceptance 4): the twin's palm view with the
// overlay beside the outside view, read back with OpenCV frame by frame.
#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <cstdio>
#include <opencv2/core.hpp>
#include <opencv2/videoio.hpp>

#include "ijpf/hal/tracker.h"
#include "ijpf/hal/video.h"
#include "ijpf/sim/grasp.h"
#include "ijpf/sim/renderer.h"

namespace ijpf::sim {
namespace {

TEST(TrackingVideo, WrittenHeadlessAndReadBack) {
  const HandModel model = load_hand_model(IJPF_SOURCE_DIR "/urdf/model_o.urdf");
  const ObjectModel object = load_object_model(IJPF_SOURCE_DIR "/urdf/objects/blue_prism.urdf");
  HandWorld world(model, WorldSettings{});
  const GraspResult g = establish_grasp(world, object, default_placement(object));
  ASSERT_TRUE(g.ok) << g.failure;
  const hal::CameraIntrinsics cam;
  hal::TrackerSettings ts;
  ts.tag_id = object.tag_id;
  ts.tag_size = object.tag_size;
  const hal::TagTracker tracker(cam, ts);
  Renderer renderer(5);
  const Eigen::Isometry3d X_PC = palm_camera_pose(world);
  const std::string path = ::testing::TempDir() + "ijpf_tracking_" + std::to_string(getpid()) + ".mp4";
  std::vector<Eigen::Vector3d> goal, pom;
  std::vector<cv::Mat> written;
  const int n = 24;
  {
    // At a run's frame rate: one frame per 0.12 s control period, 8 1/3 frames a second, which
    // no MP4 timescale holds exactly (a rate where the last frame was lost on reading back).
    hal::VideoFile video(path, 2 * cam.width, cam.height, 1.0 / 0.12);
    const Eigen::Vector3d start = (X_PC.inverse() * world.pom_pose()).translation();
    for (int k = 0; k < n; ++k) {
      // A small circle as the goal; the thumb winds and unwinds.
      const double a = 2 * M_PI * k / n;
      goal.push_back(start + 0.002 * Eigen::Vector3d(std::cos(a) - 1, std::sin(a), 0));
      world.set_servo_goal(0, g.servo_goals[0] + 0.02 * std::sin(a));
      world.step(50);
      cv::Mat palm = renderer.render(twin_scene(world, false), X_PC, cam);
      const hal::TrackResult r = tracker.track(palm);
      if (r.ok()) pom.push_back(r.X_CP.translation());
      hal::draw_tracking_overlay(&palm, cam, r, goal, pom);
      cv::Mat both;
      cv::hconcat(palm, renderer.render(twin_scene(world, true), outside_camera_pose(), cam), both);
      video.write(both);
      written.push_back(both);
    }
    EXPECT_EQ(video.frames(), n);
    // Debian's libavcodec is built with x264: the video is H.264, as the design says.
    EXPECT_EQ(video.codec(), "avc1");
    std::printf("codec %s\n", video.codec().c_str());
  }
  EXPECT_GE(pom.size(), static_cast<std::size_t>(n - 1));
  cv::VideoCapture in(path);
  ASSERT_TRUE(in.isOpened()) << path;
  int read = 0;
  cv::Mat frame;
  double worst_psnr = 1e9;
  while (in.read(frame)) {
    EXPECT_EQ(frame.cols, 2 * cam.width);
    EXPECT_EQ(frame.rows, cam.height);
    // Each frame read back is the one written, colours in their channels: H.264 at CRF 23 keeps
    // rendered scenes above 30 dB PSNR (a swapped red and blue, or a frame out of order, falls
    // far below).
    if (read < n && frame.size() == written[read].size())
      worst_psnr = std::min(worst_psnr, cv::PSNR(frame, written[read]));
    ++read;
  }
  EXPECT_EQ(read, n);
  EXPECT_GT(worst_psnr, 30.0);
  std::printf("worst PSNR %.1f dB\n", worst_psnr);
  std::remove(path.c_str());
}

// The writer refuses odd frame sizes (H.264) with a message naming the file.
TEST(TrackingVideo, OddSizesAreAnError) {
  try {
    hal::VideoFile video(::testing::TempDir() + "odd.mp4", 641, 480, 30);
    FAIL() << "an odd width was accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("odd.mp4"), std::string::npos) << e.what();
  }
}

// A video that cannot be created (its directory does not exist) is an error naming the file, and
// nothing is left behind.
TEST(TrackingVideo, UncreatableFileIsAnError) {
  const std::string path = ::testing::TempDir() + "no-such-directory/tracking.mp4";
  try {
    hal::VideoFile video(path, 640, 480, 30);
    FAIL() << "a video was opened in a directory that does not exist";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("no-such-directory"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace ijpf::sim
