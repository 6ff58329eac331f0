#include "ijpf/hal/camera.h"

#include <cmath>
#include <stdexcept>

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

}  // namespace ijpf::hal
