// A pinhole camera in OpenCV's convention: x right, y down, z forward; pixel (u, v) with u along
// x and v along y, integer coordinates at pixel centres; no distortion unless a calibration says
// so. The renderer draws with exactly this projection, so tracked poses compare with ground truth.
#pragma once

#include <Eigen/Core>
#include <string>
#include <vector>

namespace ijpf::hal {

struct CameraIntrinsics {
  // Logitech C920-like at 640 x 480 (the paper's in-palm camera): about 78 degrees diagonal.
  int width = 640;
  int height = 480;
  double fx = 494.0, fy = 494.0;  // px
  double cx = 319.5, cy = 239.5;  // px
  // OpenCV's distortion coefficients (k1, k2, p1, p2[, k3...]); empty: none (a rendered image).
  std::vector<double> distortion;

  // The pinhole with the principal point at the image centre and the given diagonal field of
  // view (rad).
  static CameraIntrinsics from_diagonal_fov(int width, int height, double fov);
  // Throws std::invalid_argument naming the field: sizes > 0, focal lengths > 0, finite values.
  void validate() const;
  // Pixel of a point in the camera frame (z > 0), without distortion.
  Eigen::Vector2d project(const Eigen::Vector3d& p_C) const {
    return {fx * p_C.x() / p_C.z() + cx, fy * p_C.y() / p_C.z() + cy};
  }
};

// The intrinsics in an OpenCV calibration file, the YAML or XML that OpenCV's calibration tools
// (calibrateCamera, the interactive calibration app) write: camera_matrix (3 x 3),
// distortion_coefficients, image_width, image_height. Throws std::invalid_argument naming the
// file and the missing or bad entry.
CameraIntrinsics load_calibration(const std::string& path);
// Writes the intrinsics in that layout (YAML or XML by the file's extension), as
// load_calibration reads it back. Throws std::runtime_error naming the file if it cannot.
void save_calibration(const std::string& path, const CameraIntrinsics& intrinsics);

}  // namespace ijpf::hal
