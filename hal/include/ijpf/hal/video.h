// Tracking videos: the in-palm view with the detected tag's outline, the goal path (red) and the
// POM's path (green) drawn over it, optionally beside an outside view; written headless as H.264
// in MP4 through Debian's libavcodec and libavformat (x264 at its "veryfast" preset, CRF 23).
#pragma once

#include <Eigen/Core>
#include <memory>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "ijpf/hal/camera.h"
#include "ijpf/hal/tracker.h"

namespace ijpf::hal {

// Draws onto a camera image (BGR): polylines of 3-D points in the camera frame (goal red, POM
// green; points behind the camera skipped), the tag's outline and status.
void draw_tracking_overlay(cv::Mat* image, const CameraIntrinsics& camera, const TrackResult& track,
                           const std::vector<Eigen::Vector3d>& goal_path_C,
                           const std::vector<Eigen::Vector3d>& pom_path_C);

// A video file written frame by frame into a temporary file beside `path` and renamed to `path`
// by close(), so a run that stops early leaves no half-written video under the final name.
class VideoFile {
 public:
  // Throws std::runtime_error naming the path when no writer opens (H.264 first, then MPEG-4
  // part 2 where libavcodec lacks x264) or the file cannot be created. Width and height must be
  // even (H.264).
  VideoFile(const std::string& path, int width, int height, double fps);
  ~VideoFile();  // closes (and renames) if still open
  VideoFile(const VideoFile&) = delete;
  VideoFile& operator=(const VideoFile&) = delete;

  // A BGR frame of the size given (side-by-side views: cv::hconcat them first).
  void write(const cv::Mat& frame);
  void close();
  int frames() const;
  const std::string& codec() const;  // the FourCC of the encoder used: "avc1" or "mp4v"

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace ijpf::hal
