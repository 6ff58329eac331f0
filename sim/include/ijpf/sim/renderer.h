// Off-screen rendering of the twin with OSMesa (no display, no GLX): the in-palm camera's view of
// the fingers, the grasped object and its AprilTag, and an outside view for videos. The
// projection is the pinhole of hal::CameraIntrinsics exactly (OpenCV's convention), so a tag pose
// tracked on a rendered image compares with the simulator's ground truth.
#pragma once

#include <Eigen/Geometry>
#include <cstdint>
#include <memory>
#include <opencv2/core.hpp>
#include <vector>

#include "ijpf/hal/camera.h"
#include "ijpf/sim/hand_world.h"

namespace ijpf::sim {

// One thing to draw, in the scene's frame (the palm frame for the twin).
struct Drawable {
  enum class Kind { kBox, kCylinder, kSphere, kTag };
  Kind kind = Kind::kBox;
  Eigen::Isometry3d X_WS = Eigen::Isometry3d::Identity();
  // Box: full extents; cylinder: (radius, radius, length) along z; sphere: (radius, ., .);
  // tag: (edge of the black square, ., .), drawn in its plane z = 0 with its white border,
  // facing -z (the tag frame of AprilTag: x right, y down, z into the tag).
  Eigen::Vector3d size = Eigen::Vector3d::Zero();
  Eigen::Vector3f rgb = Eigen::Vector3f(0.5f, 0.5f, 0.5f);  // reflectance, 0 to 1
  int tag_id = -1;                                           // tag36h11 id (kTag)
};

// What a real camera adds, each settable; all zero (and light 1) is the clean mode for tests
// that need exact geometry.
struct ImageEffects {
  double pixel_noise = 0.0;  // std of additive Gaussian noise, grey levels (0 to 255)
  double blur_sigma = 0.0;   // px, Gaussian blur (defocus); 0: none
  double light = 1.0;        // scale of the light (1: the tag's white face at about full scale)
};

class Renderer {
 public:
  // `seed` seeds the pixel noise; `supersampling` renders at that many times the resolution and
  // averages (antialiased edges: the tracker's corners are subpixel). Throws std::runtime_error
  // when OSMesa cannot make a context.
  explicit Renderer(std::uint64_t seed = 1, int supersampling = 2);
  ~Renderer();
  Renderer(const Renderer&) = delete;
  Renderer& operator=(const Renderer&) = delete;

  // The scene seen by a camera at X_WC (camera frame in the scene frame, OpenCV axes): a BGR
  // image of the camera's size.
  cv::Mat render(const std::vector<Drawable>& scene, const Eigen::Isometry3d& X_WC,
                 const hal::CameraIntrinsics& camera, const ImageEffects& effects = {});
  // Only `region` (px, clipped to the image) of that image, the way a camera reads out a window:
  // an image of the camera's size whose pixels inside the region are those of the whole frame
  // (the same projection, shifted by whole pixels; blur taken from beyond the region's edge) and
  // black outside it. The pixel noise is drawn for the region's pixels only, so it differs from
  // the whole frame's draw but not in distribution. Rasterization cost scales with the region's
  // area. An empty region (after clipping) throws std::invalid_argument.
  cv::Mat render(const std::vector<Drawable>& scene, const Eigen::Isometry3d& X_WC,
                 const hal::CameraIntrinsics& camera, const ImageEffects& effects,
                 const cv::Rect& region);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// The twin as drawables in the palm frame: the fingers and pads, the grasped object in its URDF
// colour, its tag. The palm plate is left out of the in-palm camera's view (the camera looks
// through a window in it) and drawn for outside views.
std::vector<Drawable> twin_scene(const HandWorld& world, bool with_palm);
// The in-palm camera (the hand description's link "camera") in the palm frame.
Eigen::Isometry3d palm_camera_pose(const HandWorld& world);
// A camera at `eye` looking at `target` (palm frame), image up along `up`.
Eigen::Isometry3d look_at(const Eigen::Vector3d& eye, const Eigen::Vector3d& target,
                          const Eigen::Vector3d& up);
// The outside view used in videos: from the side and above, 0.3 m from the grasp.
Eigen::Isometry3d outside_camera_pose();

}  // namespace ijpf::sim
