#include "ijpf/hal/video.h"

#include <cstdio>
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>
#include <stdexcept>

namespace ijpf::hal {

void draw_tracking_overlay(cv::Mat* image, const CameraIntrinsics& camera, const TrackResult& track,
                           const std::vector<Eigen::Vector3d>& goal_path_C,
                           const std::vector<Eigen::Vector3d>& pom_path_C) {
  auto polyline = [&](const std::vector<Eigen::Vector3d>& path, const cv::Scalar& colour) {
    std::vector<cv::Point> px;
    for (const Eigen::Vector3d& p : path) {
      if (!(p.z() > 1e-4)) continue;
      const Eigen::Vector2d uv = camera.project(p);
      // Fixed point with 4 fractional bits: subpixel lines.
      px.emplace_back(static_cast<int>(std::lround(uv.x() * 16)), static_cast<int>(std::lround(uv.y() * 16)));
    }
    if (px.size() >= 2) cv::polylines(*image, px, false, colour, 1, cv::LINE_AA, 4);
  };
  polyline(goal_path_C, cv::Scalar(0, 0, 255));
  polyline(pom_path_C, cv::Scalar(0, 200, 0));
  if (track.has_corners) {
    std::vector<cv::Point> q;
    for (const Eigen::Vector2d& c : track.corners)
      q.emplace_back(static_cast<int>(std::lround(c.x() * 16)), static_cast<int>(std::lround(c.y() * 16)));
    const cv::Scalar colour = track.ok() ? cv::Scalar(255, 200, 0) : cv::Scalar(0, 165, 255);
    cv::polylines(*image, q, true, colour, 1, cv::LINE_AA, 4);
  }
  std::string label = std::string("tag ") + to_string(track.status);
  if (track.ok()) {
    char buf[96];
    const Eigen::Vector3d t = track.X_CP.translation() * 1e3;
    std::snprintf(buf, sizeof buf, "  POM %.2f %.2f %.2f mm", t.x(), t.y(), t.z());
    label += buf;
  }
  cv::putText(*image, label, cv::Point(8, 20), cv::FONT_HERSHEY_SIMPLEX, 0.5,
              track.ok() ? cv::Scalar(255, 255, 255) : cv::Scalar(0, 165, 255), 1, cv::LINE_AA);
}

struct VideoFile::Impl {
  std::string path, temp, codec;
  cv::Size size;
  cv::VideoWriter writer;
  int frames = 0;
  bool open = false;
};

VideoFile::VideoFile(const std::string& path, int width, int height, double fps)
    : impl_(std::make_unique<Impl>()) {
  if (width <= 0 || height <= 0 || width % 2 || height % 2)
    throw std::invalid_argument(path + ": video frames must have even, positive sizes; got " +
                                std::to_string(width) + " x " + std::to_string(height));
  if (!(fps > 0)) throw std::invalid_argument(path + ": video fps must be > 0");
  Impl& m = *impl_;
  m.path = path;
  // The temporary keeps the .mp4 extension: OpenCV picks the container from it.
  const std::size_t slash = path.find_last_of('/');
  m.temp = path.substr(0, slash == std::string::npos ? 0 : slash + 1) + ".partial-" +
           path.substr(slash == std::string::npos ? 0 : slash + 1);
  m.size = cv::Size(width, height);
  for (const char* fourcc : {"avc1", "mp4v"}) {
    m.writer.open(m.temp, cv::CAP_FFMPEG,
                  cv::VideoWriter::fourcc(fourcc[0], fourcc[1], fourcc[2], fourcc[3]), fps, m.size);
    if (m.writer.isOpened()) {
      m.codec = fourcc;
      break;
    }
  }
  if (!m.writer.isOpened())
    throw std::runtime_error(path + ": no video writer opened (tried H.264 avc1 and mp4v through ffmpeg)");
  m.open = true;
}

VideoFile::~VideoFile() {
  try {
    close();
  } catch (...) {
  }
}

void VideoFile::write(const cv::Mat& frame) {
  Impl& m = *impl_;
  if (!m.open) throw std::logic_error(m.path + ": video already closed");
  if (frame.size() != m.size || frame.type() != CV_8UC3)
    throw std::invalid_argument(m.path + ": frame must be BGR " + std::to_string(m.size.width) +
                                " x " + std::to_string(m.size.height));
  m.writer.write(frame);
  ++m.frames;
}

void VideoFile::close() {
  Impl& m = *impl_;
  if (!m.open) return;
  m.writer.release();
  m.open = false;
  if (std::rename(m.temp.c_str(), m.path.c_str()) != 0)
    throw std::runtime_error(m.path + ": could not rename the finished video into place");
}

int VideoFile::frames() const { return impl_->frames; }
const std::string& VideoFile::codec() const { return impl_->codec; }

}  // namespace ijpf::hal
