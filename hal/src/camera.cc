#include "ijpf/hal/camera.h"

#include <cmath>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <opencv2/core.hpp>
#include <stdexcept>
#include <string>

namespace ijpf::hal {

CameraIntrinsics CameraIntrinsics::from_diagonal_fov(int width, int height, double fov) {
  if (width <= 0 || height <= 0) throw std::invalid_argument("camera width and height must be > 0");
  if (!(fov > 0 && fov < M_PI)) throw std::invalid_argument("camera field of view must be in (0, pi)");
  CameraIntrinsics c;
  c.width = width;
  c.height = height;
  const double half_diagonal = 0.5 * std::hypot(width, height);
  c.fx = c.fy = half_diagonal / std::tan(fov / 2);
  c.cx = (width - 1) / 2.0;
  c.cy = (height - 1) / 2.0;
  return c;
}

void CameraIntrinsics::validate() const {
  if (width <= 0 || height <= 0)
    throw std::invalid_argument("camera: width and height must be > 0; got " +
                                std::to_string(width) + " x " + std::to_string(height));
  if (!(fx > 0 && fy > 0 && std::isfinite(fx) && std::isfinite(fy)))
    throw std::invalid_argument("camera: fx and fy must be finite and > 0");
  if (!std::isfinite(cx) || !std::isfinite(cy))
    throw std::invalid_argument("camera: cx and cy must be finite");
  for (double d : distortion)
    if (!std::isfinite(d)) throw std::invalid_argument("camera: distortion coefficients must be finite");
}

namespace {
// OpenCV's messages run over lines and end with one; ours are one line.
std::string one_line(std::string m) {
  for (char& c : m)
    if (c == '\n' || c == '\r') c = ' ';
  while (!m.empty() && m.back() == ' ') m.pop_back();
  return m;
}
}  // namespace

CameraIntrinsics load_calibration(const std::string& path) {
  if (!std::filesystem::is_regular_file(path)) throw std::invalid_argument(path + ": no such calibration file");
  // A calibration file is a small text file. OpenCV 4.6's parsers are not safe on anything else
  // (a NUL byte in an XML file crashed FileStorage::open: found by fuzz_calibration), so they
  // are given text only.
  {
    std::ifstream in(path, std::ios::binary);
    std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    if (text.size() > (1u << 20)) throw std::invalid_argument(path + ": not an OpenCV calibration file (over 1 MB)");
    for (std::size_t i = 0; i < text.size(); ++i) {
      const auto c = static_cast<unsigned char>(text[i]);
      if ((c < 0x20 && c != '\n' && c != '\r' && c != '\t') || c == 0x7f)
        throw std::invalid_argument(path + ": not an OpenCV calibration file (a control character at byte " +
                                    std::to_string(i + 1) + ": not text)");
    }
  }
  cv::FileStorage fs;
  try {
    fs.open(path, cv::FileStorage::READ);
  } catch (const cv::Exception& e) {
    throw std::invalid_argument(path + ": not an OpenCV calibration file (" + one_line(e.msg) + ")");
  } catch (const std::exception& e) {  // OpenCV's parser lets some of the standard library's through
    throw std::invalid_argument(path + ": not an OpenCV calibration file (" + one_line(e.what()) + ")");
  }
  if (!fs.isOpened()) throw std::invalid_argument(path + ": not an OpenCV calibration file");
  // Two layouts: calibration.cpp's sample (camera_matrix, distortion_coefficients,
  // image_width, image_height) and opencv_interactive-calibration's (cameraMatrix, dist_coeffs,
  // cameraResolution [w, h]).
  auto need = [&](const char* key, const char* other) {
    cv::FileNode n = fs[key];
    if (n.empty()) n = fs[other];
    if (n.empty()) throw std::invalid_argument(path + ": " + key + ": missing");
    // A matrix says its size before OpenCV allocates it: a calibration has a 3 x 3 and at most
    // 14 coefficients, not the gigabytes a corrupt file can declare.
    if (n.isMap() && !n["rows"].empty()) {
      const double rows = n["rows"].real(), cols = n["cols"].real();
      if (!(rows >= 0 && cols >= 0 && rows * cols <= 64))
        throw std::invalid_argument(path + ": " + key + ": a matrix of " + std::to_string(rows) + " x " + std::to_string(cols) +
                                    "; expected 3 x 3, or up to 14 coefficients");
    }
    return n;
  };
  CameraIntrinsics c;
  cv::Mat k, d;
  try {
    if (!fs["cameraResolution"].empty() && fs["image_width"].empty()) {
      std::vector<int> wh;
      fs["cameraResolution"] >> wh;
      if (wh.size() != 2) throw std::invalid_argument(path + ": cameraResolution: expected [width, height]");
      c.width = wh[0];
      c.height = wh[1];
    } else {
      need("image_width", "image_width") >> c.width;
      need("image_height", "image_height") >> c.height;
    }
    need("camera_matrix", "cameraMatrix") >> k;
    need("distortion_coefficients", "dist_coeffs") >> d;
  } catch (const cv::Exception& e) {
    throw std::invalid_argument(path + ": unreadable entry (" + one_line(e.msg) + ")");
  } catch (const std::invalid_argument&) {
    throw;
  } catch (const std::exception& e) {
    throw std::invalid_argument(path + ": unreadable entry (" + one_line(e.what()) + ")");
  }
  if (k.rows != 3 || k.cols != 3) throw std::invalid_argument(path + ": camera_matrix: expected 3 x 3");
  k.convertTo(k, CV_64F);
  c.fx = k.at<double>(0, 0);
  c.fy = k.at<double>(1, 1);
  c.cx = k.at<double>(0, 2);
  c.cy = k.at<double>(1, 2);
  if (!d.empty()) {
    d.convertTo(d, CV_64F);
    if (d.total() != 4 && d.total() != 5 && d.total() != 8 && d.total() != 12 && d.total() != 14)
      throw std::invalid_argument(path + ": distortion_coefficients: expected 4, 5, 8, 12 or 14 values");
    c.distortion.assign(d.begin<double>(), d.end<double>());
  }
  try {
    c.validate();
  } catch (const std::invalid_argument& e) {
    throw std::invalid_argument(path + ": " + e.what());
  }
  return c;
}

}  // namespace ijpf::hal
