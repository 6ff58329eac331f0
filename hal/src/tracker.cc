#include "ijpf/hal/tracker.h"

#include <apriltag/apriltag.h>
#include <apriltag/tag36h11.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <optional>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>
#include <stdexcept>
#include <vector>

namespace ijpf::hal {

const char* to_string(TrackStatus s) {
  switch (s) {
    case TrackStatus::kOk: return "ok";
    case TrackStatus::kLost: return "lost";
    case TrackStatus::kAmbiguous: return "ambiguous";
    case TrackStatus::kRejected: return "rejected";
  }
  return "?";
}

struct TagTracker::Impl {
  CameraIntrinsics camera;
  TrackerSettings settings;
  apriltag_family_t* family = nullptr;
  apriltag_detector_t* detector = nullptr;
  cv::Mat K, dist;
  std::vector<cv::Point3d> object_points;
  std::optional<cv::Rect> last;  // the tag's corners' bounding box in the last frame it was found
  // The grey image, one row longer than the camera's (see track_window), kept between frames.
  cv::Mat padded;
  std::vector<double> profile, offsets;  // refine_corners' samples along one normal, their offsets

  ~Impl() {
    if (detector) apriltag_detector_destroy(detector);
    if (family) tag36h11_destroy(family);
  }
};

TagTracker::TagTracker(const CameraIntrinsics& camera, const TrackerSettings& s)
    : impl_(std::make_unique<Impl>()) {
  camera.validate();
  if (s.tag_id < 0 || s.tag_id > 586)
    throw std::invalid_argument("tracker: tag_id must be a tag36h11 id, 0 to 586; got " +
                                std::to_string(s.tag_id));
  if (!(s.tag_size > 0) || !std::isfinite(s.tag_size))
    throw std::invalid_argument("tracker: tag_size must be > 0 m");
  if (!(s.quad_decimate >= 1.0f)) throw std::invalid_argument("tracker: quad_decimate must be >= 1");
  if (s.threads < 1) throw std::invalid_argument("tracker: threads must be >= 1");
  if (!(s.max_flip_position >= 0)) throw std::invalid_argument("tracker: max_flip_position must be >= 0 m");
  if (!(s.search_margin >= 0) || !std::isfinite(s.search_margin))
    throw std::invalid_argument("tracker: search_margin must be >= 0 tag widths");
  if (s.max_hamming < 0 || s.max_hamming > 2)
    throw std::invalid_argument("tracker: max_hamming must be 0, 1 or 2");
  Impl& m = *impl_;
  m.camera = camera;
  m.settings = s;
  m.family = tag36h11_create();
  m.detector = apriltag_detector_create();
  apriltag_detector_add_family_bits(m.detector, m.family, s.max_hamming);
  m.detector->quad_decimate = s.quad_decimate;
  m.detector->quad_sigma = s.quad_sigma;
  m.detector->nthreads = s.threads;
  m.detector->refine_edges = true;
  m.detector->decode_sharpening = 0.25;
  m.K = (cv::Mat_<double>(3, 3) << camera.fx, 0, camera.cx, 0, camera.fy, camera.cy, 0, 0, 1);
  m.dist = cv::Mat(camera.distortion, true);
  const double h = s.tag_size / 2;
  // The order SOLVEPNP_IPPE_SQUARE requires, and the tag frame (x right, y down, z into the tag).
  m.object_points = {{-h, h, 0}, {h, h, 0}, {h, -h, 0}, {-h, -h, 0}};
}

TagTracker::~TagTracker() = default;
const CameraIntrinsics& TagTracker::camera() const { return impl_->camera; }
const TrackerSettings& TagTracker::settings() const { return impl_->settings; }

namespace {

Eigen::Isometry3d pose_from(const cv::Mat& rvec, const cv::Mat& tvec) {
  cv::Mat R;
  cv::Rodrigues(rvec, R);
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) X.linear()(i, j) = R.at<double>(i, j);
    X.translation()(i) = tvec.at<double>(i);
  }
  return X;
}

// The grey level at (x, y), bilinear; NaN outside `seen` (the pixels the camera read).
double bilinear(const cv::Mat& grey, const cv::Rect& seen, double x, double y) {
  const int x0 = static_cast<int>(std::floor(x)), y0 = static_cast<int>(std::floor(y));
  if (x0 < seen.x || y0 < seen.y || x0 + 1 >= seen.x + seen.width || y0 + 1 >= seen.y + seen.height) return NAN;
  const double fx = x - x0, fy = y - y0;
  const uint8_t* r0 = grey.ptr<uint8_t>(y0);
  const uint8_t* r1 = grey.ptr<uint8_t>(y0 + 1);
  return (1 - fy) * ((1 - fx) * r0[x0] + fx * r0[x0 + 1]) + fy * ((1 - fx) * r1[x0] + fx * r1[x0 + 1]);
}

// Subpixel corners from the tag's four outer edges. AprilTag's corners come from lines fitted to
// a thresholded image and are a few tenths of a pixel off on antialiased, noisy edges. Here each
// edge of the black square is found along many normals (between its 20% and 80%, away from the
// rounded corners) at the level halfway between the black border inside and the white ring
// outside, both sampled within one cell of the edge (a cell is an eighth of the black square,
// and both rings are a cell wide); a line through those points per edge, and the corners are
// where neighbouring lines meet. On a rendered tag this cuts the corner error about in half.
// Leaves a corner as it was where an edge gives too few points.
//
// Each normal's profile runs from -0.6 to +0.6 cell in 0.1 px steps. The levels come from its
// outer parts (beyond 0.3 cell each side); the crossing taken is the one nearest the current edge
// estimate (t = 0). The inner samples are read only as far out from t = 0 as that search needs:
// the result is the one of reading them all (the nearest crossing, the first on a tie), at about
// half the samples, as the crossing lies within a few tenths of a pixel of AprilTag's edge.
// `profile` holds the samples, NaN where not read; `offsets` their offsets along the normal (both
// buffers are the tracker's, kept between frames).
void refine_corners(const cv::Mat& grey, const cv::Rect& seen, std::vector<cv::Point2d>* corners,
                    std::vector<double>* profile, std::vector<double>* offsets_buffer) {
  std::vector<cv::Point2d>& p = *corners;
  const cv::Point2d centre = (p[0] + p[1] + p[2] + p[3]) / 4;
  double side = 0;
  for (int i = 0; i < 4; ++i) side += cv::norm(p[i] - p[(i + 1) % 4]) / 4;
  const double cell = side / 8;
  if (cell < 3) return;  // too small to sample inside one cell
  // The profile's sample offsets (accumulated in steps, as they always were) and its two levels'
  // parts, by the offset's nominal value -reach + i step.
  const double step = 0.1, reach = 0.6 * cell;
  std::vector<double>& offsets = *offsets_buffer;
  offsets.clear();
  for (double t = -reach; t <= reach + 1e-9; t += step) offsets.push_back(t);
  const int m = static_cast<int>(offsets.size());
  auto nominal = [&](double i) { return -reach + i * step; };
  // The pair (i, i + 1) whose span holds t = 0, and the least |t| a crossing in pair i can have.
  int centre_pair = 0;
  while (centre_pair + 2 < m && nominal(centre_pair + 1) <= 0) ++centre_pair;
  auto least = [&](int i) {
    const double lo = nominal(i), hi = nominal(i + 1);
    return lo <= 0 && hi >= 0 ? 0.0 : std::min(std::abs(lo), std::abs(hi));
  };
  std::array<cv::Vec4d, 4> lines;  // (dx, dy, x0, y0)
  for (int e = 0; e < 4; ++e) {
    const cv::Point2d a = p[e], b = p[(e + 1) % 4];
    const cv::Point2d d = (b - a) / cv::norm(b - a);
    cv::Point2d n(-d.y, d.x);
    if (n.dot((a + b) / 2 - centre) < 0) n = -n;  // pointing out of the tag
    std::vector<cv::Point2d> edge;
    const int samples = std::max(8, static_cast<int>(cv::norm(b - a) / 1.5));
    for (int k = 0; k < samples; ++k) {
      const cv::Point2d base = a + (b - a) * (0.2 + 0.6 * (k + 0.5) / samples);
      std::vector<double>& prof = *profile;
      prof.assign(m, NAN);
      auto sample = [&](int i) {
        if (std::isnan(prof[i])) {
          const cv::Point2d q = base + n * offsets[i];
          prof[i] = bilinear(grey, seen, q.x, q.y);
        }
        return prof[i];
      };
      // The outer parts, the first and last samples among them. Every sample lies on the segment
      // between those two (each coordinate is monotonic in the offset, rounding included), and
      // what was read is a rectangle: where both ends were read, so was every sample between.
      double black = 0, white = 0;
      int nb = 0, nw = 0;
      bool valid = true;
      for (int i = 0; i < m && valid; ++i) {
        const bool inside = nominal(i) < -0.3 * cell, outside = nominal(i) > 0.3 * cell;
        if (!inside && !outside) continue;  // an inner sample: read by the crossing's search
        if (std::isnan(sample(i))) valid = false;
        if (inside) black += prof[i], ++nb;
        else white += prof[i], ++nw;
      }
      if (!valid || nb == 0 || nw == 0) continue;
      black /= nb;
      white /= nw;
      if (white - black < 20) continue;
      const double mid = 0.5 * (black + white);
      // The crossing nearest to the current edge estimate (t = 0), the first on a tie: pairs
      // taken outward from t = 0, until the next could only hold a crossing farther out.
      double best = NAN;
      int best_pair = m;
      int left = centre_pair, right = centre_pair + 1;
      while (left >= 0 || right + 1 < m) {
        const bool take_left = right + 1 >= m || (left >= 0 && least(left) <= least(right));
        const int i = take_left ? left-- : right++;
        if (!std::isnan(best) && least(i) > std::abs(best) + 1e-9) {
          if (take_left) left = -1;  // every pair farther out on this side is farther still
          else right = m;
          continue;
        }
        const double p0 = sample(i), p1 = sample(i + 1);
        if ((p0 - mid) * (p1 - mid) <= 0 && p0 != p1) {
          const double t = -reach + (i + (mid - p0) / (p1 - p0)) * step;
          if (std::isnan(best) || std::abs(t) < std::abs(best) || (std::abs(t) == std::abs(best) && i < best_pair))
            best = t, best_pair = i;
        }
      }
      if (!std::isnan(best)) edge.push_back(base + n * best);
    }
    if (edge.size() < 6) return;
    cv::Vec4f line;
    std::vector<cv::Point2f> pts(edge.begin(), edge.end());
    cv::fitLine(pts, line, cv::DIST_L2, 0, 0.001, 0.001);
    lines[e] = cv::Vec4d(line[0], line[1], line[2], line[3]);
  }
  std::vector<cv::Point2d> refined(4);
  for (int i = 0; i < 4; ++i) {
    // Corner i lies on edge i - 1 (from corner i - 1 to i) and edge i (from i to i + 1).
    const cv::Vec4d& l1 = lines[(i + 3) % 4];
    const cv::Vec4d& l2 = lines[i];
    const double det = l1[0] * (-l2[1]) - l1[1] * (-l2[0]);
    if (std::abs(det) < 1e-6) return;
    const double rx = l2[2] - l1[2], ry = l2[3] - l1[3];
    const double s1 = (rx * (-l2[1]) - ry * (-l2[0])) / det;
    refined[i] = cv::Point2d(l1[2] + s1 * l1[0], l1[3] + s1 * l1[1]);
    if (cv::norm(refined[i] - p[i]) > cell / 2) return;  // not the corner AprilTag found
  }
  p = refined;
}

}  // namespace

bool resolve_flip(const TrackerSettings& s, double e1, const Eigen::Isometry3d& X1, Eigen::Isometry3d* X,
                  TrackResult* r) {
  const double e0 = r->reprojection_px;
  const Eigen::Quaterniond q0(X->linear()), q1(X1.linear());
  const double separation = q0.angularDistance(q1);
  r->ambiguity_ratio = e1 / std::max(e0, 1e-12);
  if (r->ambiguity_ratio >= s.min_ambiguity_ratio) return true;
  const double apart = ((*X * s.X_TP).translation() - (X1 * s.X_TP).translation()).norm();
  if (separation > s.max_flip_separation && !(s.position_only && apart <= s.max_flip_position)) {
    r->status = TrackStatus::kAmbiguous;
    r->reason = "two poses " + std::to_string(separation * 180 / M_PI) + " degrees apart fit the corners almost equally (" +
                std::to_string(e0) + " and " + std::to_string(e1) + " px) and put the POM " + std::to_string(1e3 * apart) +
                " mm apart";
    return false;
  }
  X->linear() = q0.slerp(0.5, q1).toRotationMatrix();
  X->translation() = 0.5 * (X->translation() + X1.translation());
  r->rotation_uncertainty = separation / 2;
  return true;
}

cv::Rect TagTracker::search_region() const {
  const Impl& m = *impl_;
  if (!m.settings.search_near_last || !m.last) return {};
  // Around the last find: its box grown by the margin, the origin on AprilTag's 4-pixel
  // threshold tiles so the region's tiles are the whole image's.
  const cv::Rect& b = *m.last;
  const int grow = static_cast<int>(std::ceil(m.settings.search_margin * std::max(b.width, b.height)));
  const int x0 = std::max(0, (b.x - grow) / 4 * 4), y0 = std::max(0, (b.y - grow) / 4 * 4);
  const cv::Rect region =
      cv::Rect(x0, y0, b.x + b.width + grow - x0, b.y + b.height + grow - y0) & cv::Rect(0, 0, m.camera.width, m.camera.height);
  if (region.width < 16 || region.height < 16) return {};
  return region;
}

TrackResult TagTracker::track(const cv::Mat& image) const { return track_window(image, cv::Rect()); }

TrackResult TagTracker::track_window(const cv::Mat& image, const cv::Rect& window) const {
  Impl& m = *impl_;
  TrackResult r;
  if (image.empty() || image.cols != m.camera.width || image.rows != m.camera.height)
    throw std::invalid_argument("tracker: image is " + std::to_string(image.cols) + " x " +
                                std::to_string(image.rows) + ", the camera " +
                                std::to_string(m.camera.width) + " x " + std::to_string(m.camera.height));
  if (image.type() != CV_8UC1 && image.type() != CV_8UC3)
    throw std::invalid_argument("tracker: image must be 8-bit grey or BGR");
  const cv::Rect whole(0, 0, image.cols, image.rows);
  // What the camera read: the whole image, or the window it was asked for; only that is made grey
  // (the rest of the buffer is never looked at).
  const cv::Rect readable = window.empty() ? whole : window & whole;
  if (readable.width < 16 || readable.height < 16)
    throw std::invalid_argument("tracker: the window read out (" + std::to_string(window.width) + " x " +
                                std::to_string(window.height) + " at " + std::to_string(window.x) + ", " +
                                std::to_string(window.y) + ") has fewer than 16 x 16 pixels in the image");
  // The grey image in a buffer one row longer than the image: AprilTag copies a region of it
  // as height x stride bytes from the region's first pixel, which for a region on the bottom
  // edge runs up to a row past the image (AddressSanitizer found it); the spare row takes that.
  m.padded.create(image.rows + 1, image.cols, CV_8UC1);
  cv::Mat grey = m.padded.rowRange(0, image.rows);
  // Grey from the frame's pixels; again for the region before the whole image is searched where
  // the region did not give the tag: AprilTag blurs the image it is given in place (its
  // quad_sigma, at full resolution), and the region would be searched blurred twice.
  auto make_grey = [&](const cv::Rect& part) {
    cv::Mat dst = grey(part);
    if (image.type() == CV_8UC1) image(part).copyTo(dst);
    else cv::cvtColor(image(part), dst, cv::COLOR_BGR2GRAY);
    CV_Assert(dst.data == grey.data + part.y * grey.step[0] + part.x);  // written in place
  };
  make_grey(readable);

  // AprilTag on a region of the grey image (Debian's libapriltag exports no image constructor:
  // the region of our buffer is wrapped), the tag's best detection kept, its corners in the
  // whole image's pixels.
  zarray_t* detections = nullptr;
  const apriltag_detection_t* best = nullptr;
  cv::Point offset;
  auto detect = [&](const cv::Rect& region) {
    if (detections) apriltag_detections_destroy(detections);
    best = nullptr;
    r.other_tags = 0;
    offset = region.tl();
    image_u8_t im{region.width, region.height, static_cast<int32_t>(grey.step[0]),
                  grey.data + region.y * grey.step[0] + region.x};
    detections = apriltag_detector_detect(m.detector, &im);
    for (int i = 0; i < zarray_size(detections); ++i) {
      apriltag_detection_t* d = nullptr;
      zarray_get(detections, i, &d);
      if (d->id != m.settings.tag_id) {
        ++r.other_tags;
        continue;
      }
      if (d->hamming > m.settings.max_hamming || d->decision_margin < m.settings.min_decision_margin)
        continue;
      if (best == nullptr || d->decision_margin > best->decision_margin) best = d;
    }
  };
  // A tag found in the region counts only when it lies well inside it: the white ring round its
  // black square and what the corner refinement samples beyond the square's edges (a cell and a
  // pixel or two) within the region, but for sides where the region meets the image's edge. A tag
  // that the region's edge cuts gives poorer corners there than in the whole image (AprilTag's
  // edge refinement and ours run out of pixels), so the whole image decides; on a window read
  // out, the tag is then lost in the window, and the loop reads the whole image.
  auto well_inside = [&](const apriltag_detection_t* d, const cv::Rect& region) {
    double side = 0;
    for (int i = 0; i < 4; ++i) side += std::hypot(d->p[i][0] - d->p[(i + 1) % 4][0], d->p[i][1] - d->p[(i + 1) % 4][1]) / 4;
    const double e = 1.25 * side / 8 + 2;  // px: the ring's cell, the refinement's reach and bilinear's pixel
    for (int i = 0; i < 4; ++i) {
      const double x = d->p[i][0], y = d->p[i][1];  // region pixels
      if (region.x > 0 && x - e < 0) return false;
      if (region.y > 0 && y - e < 0) return false;
      if (region.x + region.width < grey.cols && x + e > region.width) return false;
      if (region.y + region.height < grey.rows && y + e > region.height) return false;
    }
    return true;
  };
  cv::Rect region = search_region() & readable;
  if (region.width < 16 || region.height < 16) region = cv::Rect();
  if (!region.empty()) {
    detect(region);
    if (best != nullptr && !well_inside(best, region)) best = nullptr;
    r.found_near_last = best != nullptr;
    if (best == nullptr) make_grey(region);
  }
  if (best == nullptr && region != readable) detect(readable);
  m.last.reset();
  if (best == nullptr) {
    r.status = TrackStatus::kLost;
    r.reason = "tag " + std::to_string(m.settings.tag_id) + " not found" +
               (readable != whole ? std::string(" in the window read out") : std::string()) +
               (r.other_tags ? " (" + std::to_string(r.other_tags) + " other tags in view)" : "");
    apriltag_detections_destroy(detections);
    return r;
  }
  r.has_corners = true;
  r.decision_margin = best->decision_margin;
  std::vector<cv::Point2d> pixels(4);
  for (int i = 0; i < 4; ++i) {
    // AprilTag's corner i wraps counter-clockwise from the tag's bottom left as the tag image is
    // drawn: the same order as the object points. AprilTag puts pixel centres at +0.5 (a pixel
    // covers [i, i + 1)); OpenCV at the integers.
    pixels[i] = cv::Point2d(best->p[i][0] + offset.x - 0.5, best->p[i][1] + offset.y - 0.5);
    r.corners[i] = Eigen::Vector2d(pixels[i].x, pixels[i].y);
  }
  apriltag_detections_destroy(detections);
  {
    std::vector<cv::Point2f> c(pixels.begin(), pixels.end());
    m.last = cv::boundingRect(c) & whole;
  }
  if (m.settings.refine_corners) refine_corners(grey, readable, &pixels, &m.profile, &m.offsets);
  for (int i = 0; i < 4; ++i) r.corners[i] = Eigen::Vector2d(pixels[i].x, pixels[i].y);

  std::vector<cv::Mat> rvecs, tvecs;
  cv::Mat errors;
  const int n = cv::solvePnPGeneric(m.object_points, pixels, m.K, m.dist, rvecs, tvecs, false,
                                    cv::SOLVEPNP_IPPE_SQUARE, cv::noArray(), cv::noArray(), errors);
  if (n < 1) {
    r.status = TrackStatus::kRejected;
    r.reason = "no pose fits the tag's corners";
    return r;
  }
  Eigen::Isometry3d X = pose_from(rvecs[0], tvecs[0]);
  const double e0 = errors.at<double>(0);
  r.reprojection_px = e0;
  r.ambiguity_ratio = INFINITY;
  if (n > 1) {
    const Eigen::Isometry3d X1 = pose_from(rvecs[1], tvecs[1]);
    if (!resolve_flip(m.settings, errors.at<double>(1), X1, &X, &r)) return r;
  }
  if (!(e0 <= m.settings.max_reprojection_px)) {
    r.status = TrackStatus::kRejected;
    r.reason = "the pose reprojects the corners " + std::to_string(e0) + " px off";
    return r;
  }
  r.status = TrackStatus::kOk;
  r.X_CT = X;
  r.X_CP = X * m.settings.X_TP;
  return r;
}

}  // namespace ijpf::hal
