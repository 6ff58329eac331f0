// The POM tracker: AprilTag 3 (tag36h11) detection on a camera image, the tag's pose from its four
// corners, the POM as the tag pose times a fixed offset. One piece of code for the rendered and
// the captured camera. A pose is reported only when it is unambiguous: a planar square seen
// nearly face on has two poses that explain its corners almost equally (the "flip"), and the
// tracker says so rather than guess.
#pragma once

#include <Eigen/Geometry>
#include <array>
#include <memory>
#include <opencv2/core.hpp>
#include <string>

#include "ijpf/hal/camera.h"

namespace ijpf::hal {

struct TrackerSettings {
  int tag_id = 0;             // the POM's tag36h11 id
  double tag_size = 0.02;     // m, the black square's edge
  Eigen::Isometry3d X_TP = Eigen::Isometry3d::Identity();  // the POM in the tag frame
  // Detections weaker than this (AprilTag's decision margin) or with more corrected bits are
  // not the tag.
  double min_decision_margin = 25.0;
  int max_hamming = 1;
  // The accepted pose must reproject the corners within this (px, RMS over the four).
  double max_reprojection_px = 1.0;
  // Flip test on the two planar solutions (IPPE). The other one reprojects at least
  // `min_ambiguity_ratio` times worse: the best is the pose. Otherwise the corners cannot tell
  // the two apart: if they are at most `max_flip_separation` (rad) apart (a tag seen nearly face
  // on, where both are close to the truth and agree on the position), the pose is their midpoint
  // and `rotation_uncertainty` says how far either is from it; farther apart, no pose (kAmbiguous).
  double min_ambiguity_ratio = 3.0;
  double max_flip_separation = 10.0 * M_PI / 180;
  // For a caller that uses the POM's position only (a 3-D estimator): farther apart too, the
  // midpoint is taken while the two solutions put the POM within `max_flip_position` (m) of
  // each other: the midpoint is then within half that of either (for a POM at the centre of a
  // 15 mm tag 80 mm away, two solutions 10 degrees apart were 0.13 mm apart on the twin);
  // `rotation_uncertainty` still says how little the rotation is known.
  bool position_only = false;
  double max_flip_position = 0.0002;
  // Refine AprilTag's corners from subpixel fits of the tag's four outer edges.
  bool refine_corners = true;
  // Search a region around where the tag was last found (its corners' bounding box grown by
  // `search_margin` tag widths on every side) before the whole frame; the whole frame whenever
  // the region does not give the tag well inside it (its white ring and the corner refinement's
  // reach clear of the region's edges). Off: every frame is searched whole. Half a tag width: in
  // the eight Table II scenarios (training seeds 1 to 5) the tag left it or came near its edge
  // between two frames 3 times in 21,157 frames, and the region is about a quarter of the frame
  // where one tag width made it two thirds (what the twin renders when it renders the region only).
  bool search_near_last = true;
  double search_margin = 0.5;
  // AprilTag detector: decimation of the quad search (1 = full resolution), threads.
  float quad_decimate = 1.0f;
  float quad_sigma = 0.8f;  // px, Gaussian blur before the quad search (against pixel noise)
  int threads = 1;
};

enum class TrackStatus {
  kOk,         // the tag was found and its pose is good
  kLost,       // the tag is not in the image (or too weak, or hidden)
  kAmbiguous,  // found, but its two candidate poses explain it almost equally: no pose
  kRejected,   // found, but the pose reprojects poorly (partly hidden, blurred)
};
const char* to_string(TrackStatus s);

struct TrackResult {
  TrackStatus status = TrackStatus::kLost;
  std::string reason;  // why, for anything but kOk
  Eigen::Isometry3d X_CT = Eigen::Isometry3d::Identity();  // tag in the camera frame (kOk)
  Eigen::Isometry3d X_CP = Eigen::Isometry3d::Identity();  // POM in the camera frame (kOk)
  // Quality: AprilTag's decision margin, the RMS corner reprojection error of the pose (px),
  // and how much worse the other planar solution reprojects (ratio; large is unambiguous).
  double decision_margin = 0.0;
  double reprojection_px = 0.0;
  double ambiguity_ratio = 0.0;
  double rotation_uncertainty = 0.0;  // rad: half the flip separation when the midpoint was taken
  bool has_corners = false;                    // the tag was detected (any status but kLost)
  std::array<Eigen::Vector2d, 4> corners{};    // px, in the order of the tag frame corners
                                               // (-s/2, s/2), (s/2, s/2), (s/2, -s/2), (-s/2, -s/2)
  int other_tags = 0;                          // tags with other ids in the region searched
  bool found_near_last = false;                // found in the region around the last find, not the whole frame
  bool ok() const { return status == TrackStatus::kOk; }
};

// The flip test on the two planar solutions, as TagTracker::track applies it: `X` is the best
// pose (r->reprojection_px its error), X1 the other (error e1). Either X becomes the pose (the
// midpoint of the two where they cannot be told apart but may be taken) and true, or r gets
// kAmbiguous with its reason and false. Sets r->ambiguity_ratio and r->rotation_uncertainty.
bool resolve_flip(const TrackerSettings& settings, double e1, const Eigen::Isometry3d& X1, Eigen::Isometry3d* X,
                  TrackResult* r);

// What a control loop needs of a tracker: the POM found in one camera image. TagTracker is the
// one for cameras; tests script their own (tests/scenario/fake_hand.h).
class PomTracker {
 public:
  virtual ~PomTracker() = default;
  virtual TrackResult track(const cv::Mat& image) const = 0;
  // An image read out in a window only (CameraFrame::region; empty: the whole image): the tag is
  // looked for inside the window alone, never in the black around it.
  virtual TrackResult track_window(const cv::Mat& image, const cv::Rect& window) const {
    (void)window;
    return track(image);
  }
  // The window of the next image that the next track() searches first and that gives its result
  // whenever the tag is found in it (the rest of the image is searched only when it is not), so a
  // camera may read out just this window; empty: the whole image is needed.
  virtual cv::Rect search_region() const { return {}; }
};

class TagTracker : public PomTracker {
 public:
  // Throws std::invalid_argument naming the setting (bad intrinsics, id, size).
  TagTracker(const CameraIntrinsics& camera, const TrackerSettings& settings);
  ~TagTracker() override;
  TagTracker(const TagTracker&) = delete;
  TagTracker& operator=(const TagTracker&) = delete;

  // A grey (CV_8UC1) or colour (CV_8UC3, BGR) image of the camera's size. Remembers where the
  // tag was found for the next frame's search (search_near_last): one tracker per camera
  // stream, called from one thread at a time.
  TrackResult track(const cv::Mat& image) const override;
  TrackResult track_window(const cv::Mat& image, const cv::Rect& window) const override;
  // The region around the last find (search_near_last), as track() will search it; empty
  // before the first find, after a frame without the tag, and with search_near_last off.
  cv::Rect search_region() const override;

  const CameraIntrinsics& camera() const;
  const TrackerSettings& settings() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace ijpf::hal
