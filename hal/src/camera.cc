#include "ijpf/hal/camera.h"

#include <cctype>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <opencv2/core.hpp>
#include <yaml-cpp/yaml.h>
#include <stdexcept>
#include <string>
#include <vector>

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

// A YAML tree as OpenCV writes one: maps as indented blocks, sequences and scalars in flow form,
// scalars as they were written (OpenCV tells integers from reals by the text), quoted when they
// are not plain. Tags are left out (the matrix reader below goes by keys).
std::string opencv_scalar(const std::string& v) {
  // Plain: a name or a number. A lone sign or dot (YAML's indicators) is quoted.
  auto alnum = [](char c) { return std::isalnum(static_cast<unsigned char>(c)) != 0; };
  bool plain = !v.empty() && (alnum(v[0]) || (v.size() > 1 && (v[0] == '-' || v[0] == '+' || v[0] == '.') &&
                                               (alnum(v[1]) || v[1] == '.')));
  for (char c : v) plain = plain && (alnum(c) || c == '.' || c == '-' || c == '+' || c == '_');
  if (plain) return v;
  std::string q = "\"";
  for (char c : v) {
    if (c == '"' || c == '\\') q += '\\';
    q += c;
  }
  return q + "\"";
}
std::string opencv_flow(const YAML::Node& n) {
  if (n.IsSequence()) {
    std::string out = "[";
    for (std::size_t i = 0; i < n.size(); ++i) out += (i ? ", " : " ") + opencv_flow(n[i]);
    return out + " ]";
  }
  if (n.IsMap()) {
    std::string out = "{";
    bool first = true;
    for (const auto& kv : n) {
      out += (first ? " " : ", ") + opencv_scalar(kv.first.Scalar()) + ": " + opencv_flow(kv.second);
      first = false;
    }
    return out + " }";
  }
  if (n.IsScalar()) return opencv_scalar(n.Scalar());
  return "\"\"";
}
std::string opencv_yaml(const YAML::Node& map, int indent) {
  std::string out;
  for (const auto& kv : map) {
    if (!kv.first.IsScalar()) throw std::invalid_argument("a key that is not a name");
    out += std::string(indent, ' ') + opencv_scalar(kv.first.Scalar()) + ":";
    if (kv.second.IsMap() && kv.second.size() > 0) out += "\n" + opencv_yaml(kv.second, indent + 3);
    else out += " " + opencv_flow(kv.second) + "\n";
  }
  return out;
}
}  // namespace

CameraIntrinsics load_calibration(const std::string& path) {
  if (!std::filesystem::is_regular_file(path)) throw std::invalid_argument(path + ": no such calibration file");
  std::string rewritten;  // YAML as OpenCV reads it, from yaml-cpp's parse (empty: XML, read by OpenCV)
  // A calibration file is a small text file. OpenCV 4.6's parsers are not safe on anything else
  // (a NUL byte in an XML file crashed FileStorage::open: found by fuzz_calibration), so they
  // are given text only.
  {
    std::error_code ec;
    const std::uintmax_t size = std::filesystem::file_size(path, ec);
    if (!ec && size > (1u << 20)) throw std::invalid_argument(path + ": not an OpenCV calibration file (over 1 MB)");
    std::ifstream in(path, std::ios::binary);
    std::string text;
    text.resize(ec ? (1u << 20) : static_cast<std::size_t>(size));
    in.read(text.data(), static_cast<std::streamsize>(text.size()));
    text.resize(static_cast<std::size_t>(in.gcount()));
    if (in.peek() != std::char_traits<char>::eof()) throw std::invalid_argument(path + ": not an OpenCV calibration file (over 1 MB)");
    for (std::size_t i = 0; i < text.size(); ++i) {
      const auto c = static_cast<unsigned char>(text[i]);
      if ((c < 0x20 && c != '\n' && c != '\r' && c != '\t') || c == 0x7f)
        throw std::invalid_argument(path + ": not an OpenCV calibration file (a control character at byte " +
                                    std::to_string(i + 1) + ": not text)");
    }
    // OpenCV 4.6's YAML reader loops for ever on some malformed YAML ("%YAML:1.0\n a:]\nncv-\n",
    // found by fuzz_calibration). YAML (anything but XML, to OpenCV) is therefore parsed by
    // yaml-cpp, and OpenCV reads what yaml-cpp found written out again in the plain block form
    // OpenCV writes itself. OpenCV's "%YAML:1.0" first line is its own spelling of the
    // directive, which yaml-cpp refuses: it is left out.
    const std::size_t start = text.find_first_not_of(" \t\r\n");
    if (start != std::string::npos && text[start] != '<') {
      std::string yaml = text;
      if (yaml.compare(start, 5, "%YAML") == 0) yaml.erase(start, yaml.find('\n', start) - start);
      YAML::Node doc;
      try {
        doc = YAML::Load(yaml);
      } catch (const YAML::Exception& e) {
        throw std::invalid_argument(path + ": not an OpenCV calibration file (YAML: " + one_line(e.what()) + ")");
      }
      if (!doc.IsMap()) throw std::invalid_argument(path + ": not an OpenCV calibration file (YAML: not a map of entries)");
      try {
        rewritten = "%YAML:1.0\n---\n" + opencv_yaml(doc, 0);
      } catch (const std::exception& e) {
        throw std::invalid_argument(path + ": not an OpenCV calibration file (YAML: " + one_line(e.what()) + ")");
      }
    }
  }
  cv::FileStorage fs;
  try {
    if (rewritten.empty()) fs.open(path, cv::FileStorage::READ);
    else fs.open(rewritten, cv::FileStorage::READ | cv::FileStorage::MEMORY | cv::FileStorage::FORMAT_YAML);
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
    return n;
  };
  // A matrix as OpenCV writes one (rows, cols, dt, data), read value by value. OpenCV's own
  // reader (`node >> cv::Mat`) allocates whatever size the file declares before it reads the
  // data: an !!opencv-nd-matrix of 10^9 values took gigabytes and stalled for seconds (found by
  // fuzz_calibration in CI). A calibration's matrices are 2-D, 3 x 3 and up to 14 values.
  auto matrix = [&](const char* key, const char* other, int& rows, int& cols) {
    const cv::FileNode n = need(key, other);
    const std::string where = path + ": " + key + ": ";
    if (!n.isMap() || n["rows"].empty() || n["cols"].empty())
      throw std::invalid_argument(where + "expected a 2-D matrix (rows, cols, dt, data)");
    if (!n["rows"].isInt() || !n["cols"].isInt()) throw std::invalid_argument(where + "rows and cols must be integers");
    rows = static_cast<int>(n["rows"]);
    cols = static_cast<int>(n["cols"]);
    if (rows < 0 || cols < 0 || static_cast<long long>(rows) * cols > 64)
      throw std::invalid_argument(where + "a matrix of " + std::to_string(rows) + " x " + std::to_string(cols) +
                                  "; expected 3 x 3, or up to 14 coefficients");
    const cv::FileNode data = n["data"];
    std::vector<double> values;
    if (data.empty()) {
      // no values: only an empty matrix (OpenCV writes a 0 x 0 one without data)
    } else if (data.isSeq()) {
      if (data.size() > 64) throw std::invalid_argument(where + "data: " + std::to_string(data.size()) + " values; expected " +
                                                        std::to_string(rows * cols));
      for (const cv::FileNode& v : data) {
        if (!v.isInt() && !v.isReal()) throw std::invalid_argument(where + "data: value " + std::to_string(values.size() + 1) + " is not a number");
        values.push_back(v.real());
      }
    } else if (data.isInt() || data.isReal()) {
      values.push_back(data.real());
    } else {
      throw std::invalid_argument(where + "data: expected numbers");
    }
    if (values.size() != static_cast<std::size_t>(rows) * cols)
      throw std::invalid_argument(where + "data: " + std::to_string(values.size()) + " values for a " + std::to_string(rows) +
                                  " x " + std::to_string(cols) + " matrix");
    return values;
  };
  CameraIntrinsics c;
  std::vector<double> k, d;
  int k_rows = 0, k_cols = 0, d_rows = 0, d_cols = 0;
  try {
    if (!fs["cameraResolution"].empty() && fs["image_width"].empty()) {
      const cv::FileNode r = fs["cameraResolution"];
      if (!r.isSeq() || r.size() != 2 || !r[0].isInt() || !r[1].isInt())
        throw std::invalid_argument(path + ": cameraResolution: expected [width, height]");
      c.width = static_cast<int>(r[0]);
      c.height = static_cast<int>(r[1]);
    } else {
      auto integer = [&](const char* key) {
        const cv::FileNode n = need(key, key);
        if (!n.isInt()) throw std::invalid_argument(path + ": " + key + ": expected an integer");
        return static_cast<int>(n);
      };
      c.width = integer("image_width");
      c.height = integer("image_height");
    }
    k = matrix("camera_matrix", "cameraMatrix", k_rows, k_cols);
    d = matrix("distortion_coefficients", "dist_coeffs", d_rows, d_cols);
  } catch (const cv::Exception& e) {
    throw std::invalid_argument(path + ": unreadable entry (" + one_line(e.msg) + ")");
  } catch (const std::invalid_argument&) {
    throw;
  } catch (const std::exception& e) {
    throw std::invalid_argument(path + ": unreadable entry (" + one_line(e.what()) + ")");
  }
  if (k_rows != 3 || k_cols != 3) throw std::invalid_argument(path + ": camera_matrix: expected 3 x 3");
  c.fx = k[0];
  c.fy = k[4];
  c.cx = k[2];
  c.cy = k[5];
  if (!d.empty()) {
    if (d_rows != 1 && d_cols != 1)
      throw std::invalid_argument(path + ": distortion_coefficients: a " + std::to_string(d_rows) + " x " +
                                  std::to_string(d_cols) + " matrix; expected a row or a column of coefficients");
    if (d.size() != 4 && d.size() != 5 && d.size() != 8 && d.size() != 12 && d.size() != 14)
      throw std::invalid_argument(path + ": distortion_coefficients: expected 4, 5, 8, 12 or 14 values");
    c.distortion = d;
  }
  try {
    c.validate();
  } catch (const std::invalid_argument& e) {
    throw std::invalid_argument(path + ": " + e.what());
  }
  return c;
}

void save_calibration(const std::string& path, const CameraIntrinsics& c) {
  c.validate();
  const cv::Mat k = (cv::Mat_<double>(3, 3) << c.fx, 0, c.cx, 0, c.fy, c.cy, 0, 0, 1);
  cv::Mat d = cv::Mat::zeros(1, 5, CV_64F);
  for (std::size_t i = 0; i < c.distortion.size() && i < 5; ++i) d.at<double>(0, static_cast<int>(i)) = c.distortion[i];
  if (c.distortion.size() > 5) d = cv::Mat(c.distortion, true).reshape(1, 1);
  try {
    cv::FileStorage fs(path, cv::FileStorage::WRITE);
    if (!fs.isOpened()) throw std::runtime_error(path + ": cannot write the calibration file");
    fs << "image_width" << c.width << "image_height" << c.height << "camera_matrix" << k << "distortion_coefficients" << d;
  } catch (const cv::Exception& e) {
    throw std::runtime_error(path + ": cannot write the calibration file (" + one_line(e.msg) + ")");
  }
}

}  // namespace ijpf::hal
