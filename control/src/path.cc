#include "ijpf/control/path.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <map>
#include <sstream>

namespace ijpf::control {
namespace {

// The single-stroke font: each glyph on a grid 4 wide and 6 tall (y up), strokes separated by
// '|', points "x,y" separated by spaces.
const std::map<char, const char*>& glyphs() {
  static const std::map<char, const char*> g = {
      {'A', "0,0 2,6 4,0 | 1,3 3,3"},
      {'B', "0,0 0,6 3,6 4,5 4,4 3,3 0,3 | 3,3 4,2 4,1 3,0 0,0"},
      {'C', "4,5 3,6 1,6 0,5 0,1 1,0 3,0 4,1"},
      {'D', "0,0 0,6 2,6 4,4 4,2 2,0 0,0"},
      {'E', "4,6 0,6 0,0 4,0 | 0,3 3,3"},
      {'F', "4,6 0,6 0,0 | 0,3 3,3"},
      {'G', "4,5 3,6 1,6 0,5 0,1 1,0 3,0 4,1 4,3 2,3"},
      {'H', "0,6 0,0 | 0,3 4,3 | 4,6 4,0"},
      {'I', "1,6 3,6 | 2,6 2,0 | 1,0 3,0"},
      {'J', "4,6 4,1 3,0 1,0 0,1"},
      {'K', "0,6 0,0 | 4,6 0,2 | 1,3 4,0"},
      {'L', "0,6 0,0 4,0"},
      {'M', "0,0 0,6 2,3 4,6 4,0"},
      {'N', "0,0 0,6 4,0 4,6"},
      {'O', "1,0 0,1 0,5 1,6 3,6 4,5 4,1 3,0 1,0"},
      {'P', "0,0 0,6 3,6 4,5 4,4 3,3 0,3"},
      {'Q', "1,0 0,1 0,5 1,6 3,6 4,5 4,1 3,0 1,0 | 2,2 4,0"},
      {'R', "0,0 0,6 3,6 4,5 4,4 3,3 0,3 | 1,3 4,0"},
      {'S', "4,5 3,6 1,6 0,5 0,4 1,3 3,3 4,2 4,1 3,0 1,0 0,1"},
      {'T', "0,6 4,6 | 2,6 2,0"},
      {'U', "0,6 0,1 1,0 3,0 4,1 4,6"},
      {'V', "0,6 2,0 4,6"},
      {'W', "0,6 1,0 2,4 3,0 4,6"},
      {'X', "0,6 4,0 | 0,0 4,6"},
      {'Y', "0,6 2,3 4,6 | 2,3 2,0"},
      {'Z', "0,6 4,6 0,0 4,0"},
      {'0', "1,0 0,1 0,5 1,6 3,6 4,5 4,1 3,0 1,0 | 0,1 4,5"},
      {'1', "1,5 2,6 2,0 | 1,0 3,0"},
      {'2', "0,5 1,6 3,6 4,5 4,4 0,0 4,0"},
      {'3', "0,5 1,6 3,6 4,5 4,4 3,3 1,3 | 3,3 4,2 4,1 3,0 1,0 0,1"},
      {'4', "3,0 3,6 0,2 4,2"},
      {'5', "4,6 0,6 0,3 3,3 4,2 4,1 3,0 0,0"},
      {'6', "4,5 3,6 1,6 0,5 0,1 1,0 3,0 4,1 4,2 3,3 0,3"},
      {'7', "0,6 4,6 1,0"},
      {'8', "1,3 0,4 0,5 1,6 3,6 4,5 4,4 3,3 1,3 0,2 0,1 1,0 3,0 4,1 4,2 3,3"},
      {'9', "4,3 1,3 0,4 0,5 1,6 3,6 4,5 4,1 3,0 1,0 0,1"},
  };
  return g;
}

std::vector<std::vector<Eigen::Vector2d>> parse_glyph(const char* spec) {
  std::vector<std::vector<Eigen::Vector2d>> strokes(1);
  std::istringstream in(spec);
  std::string token;
  while (in >> token) {
    if (token == "|") {
      strokes.emplace_back();
      continue;
    }
    const std::size_t comma = token.find(',');
    strokes.back().emplace_back(std::stod(token.substr(0, comma)), std::stod(token.substr(comma + 1)));
  }
  return strokes;
}

void require_positive(double v, const char* what) {
  if (!(v > 0) || !std::isfinite(v)) throw PathError(std::string(what) + " must be > 0");
}

}  // namespace

bool font_has(char c) {
  return c == ' ' || glyphs().count(static_cast<char>(std::toupper(static_cast<unsigned char>(c)))) > 0;
}

Path text_path(const std::string& text, double height) {
  require_positive(height, "text height");
  const double unit = height / 6, advance = 5;
  Path path;
  double x0 = 0;
  for (std::size_t i = 0; i < text.size(); ++i) {
    const char raw = text[i];
    const char c = static_cast<char>(std::toupper(static_cast<unsigned char>(raw)));
    if (c == ' ') {
      x0 += advance;
      continue;
    }
    const auto it = glyphs().find(c);
    if (it == glyphs().end()) {
      // Named whole: a UTF-8 character is several bytes, and half of one is not text.
      std::size_t n = 1;
      const auto lead = static_cast<unsigned char>(raw);
      if (lead >= 0xF0) n = 4;
      else if (lead >= 0xE0) n = 3;
      else if (lead >= 0xC0) n = 2;
      std::string ch = text.substr(i, n);
      bool valid = lead >= 0x20 && lead != 0x7F && (n == 1 ? lead < 0x80 : i + n <= text.size());
      for (std::size_t k = 1; valid && k < ch.size(); ++k) valid = (static_cast<unsigned char>(ch[k]) & 0xC0) == 0x80;
      char hex[8];
      std::snprintf(hex, sizeof hex, "0x%02X", lead);
      throw PathError("text: no glyph for " + (valid ? "'" + ch + "'" : std::string("the byte ") + hex) +
                      " at byte " + std::to_string(i + 1) + " of the text (the font has A-Z, 0-9 and space)");
    }
    for (const auto& stroke : parse_glyph(it->second))
      for (const Eigen::Vector2d& p : stroke)
        // Glyph y is up; the camera's y is down.
        path.emplace_back((x0 + p.x()) * unit, -p.y() * unit, 0.0);
    x0 += advance;
  }
  if (path.empty()) throw PathError("text: nothing to write");
  return relative_to_start(path);
}

Path heart_path(double width, double height, int points) {
  require_positive(width, "heart width");
  require_positive(height, "heart height");
  if (points < 8) throw PathError("heart: at least 8 points");
  // x = 16 sin^3 t, y = 13 cos t - 5 cos 2t - 2 cos 3t - cos 4t: from -16 to 16 across, from
  // -17 (the tip) to about 12 (the lobes); t = 0 is the dip between the lobes.
  std::vector<Eigen::Vector2d> raw;
  for (int i = 0; i <= points; ++i) {
    const double t = 2 * M_PI * i / points;
    raw.emplace_back(16 * std::pow(std::sin(t), 3),
                     13 * std::cos(t) - 5 * std::cos(2 * t) - 2 * std::cos(3 * t) - std::cos(4 * t));
  }
  Eigen::Vector2d lo = raw[0], hi = raw[0];
  for (const auto& p : raw) lo = lo.cwiseMin(p), hi = hi.cwiseMax(p);
  Path path;
  for (const auto& p : raw)
    path.emplace_back(p.x() / (hi.x() - lo.x()) * width, -p.y() / (hi.y() - lo.y()) * height, 0.0);
  return relative_to_start(path);
}

Path star_path(double diameter, int tips, double inner_ratio) {
  require_positive(diameter, "star diameter");
  if (tips < 3) throw PathError("star: at least 3 tips");
  if (!(inner_ratio > 0 && inner_ratio < 1)) throw PathError("star: inner_ratio must be in (0, 1)");
  Path path;
  for (int i = 0; i <= 2 * tips; ++i) {
    const double a = M_PI * i / tips;  // from the top, clockwise as the camera sees it
    const double r = (i % 2 == 0 ? 1.0 : inner_ratio) * diameter / 2;
    path.emplace_back(r * std::sin(a), -r * std::cos(a), 0.0);
  }
  return relative_to_start(path);
}

Path brush_path(double length, double pitch, int strokes) {
  require_positive(length, "brush stroke length");
  if (!(pitch >= 0) || !std::isfinite(pitch)) throw PathError("brush pitch must be >= 0");
  if (strokes < 1) throw PathError("brush: at least one stroke");
  Path path{Eigen::Vector3d::Zero()};
  for (int s = 0; s < strokes; ++s) {
    const double y = s * pitch;
    path.emplace_back(length, y, 0.0);
    path.emplace_back(0.0, y + (s + 1 < strokes ? pitch : 0.0), 0.0);
  }
  return path;
}

Path csv_path(const std::string& file) {
  std::ifstream in(file);
  if (!in) throw PathError(file + ": cannot open the path file");
  Path path;
  std::string line;
  int number = 0;
  while (std::getline(in, line)) {
    ++number;
    if (line.size() > 1000) throw PathError(file + ":" + std::to_string(number) + ": a line of more than 1000 characters");
    const std::size_t first = line.find_first_not_of(" \t\r");
    if (first == std::string::npos || line[first] == '#') continue;
    std::vector<double> values;
    std::stringstream fields(line);
    std::string field;
    bool numeric = true;
    while (std::getline(fields, field, ',')) {
      try {
        std::size_t used = 0;
        const double v = std::stod(field, &used);
        if (field.find_first_not_of(" \t\r", used) != std::string::npos || !std::isfinite(v)) numeric = false;
        values.push_back(v);
      } catch (const std::exception&) {
        numeric = false;
      }
    }
    if (!numeric && path.empty()) {
      // A header line of column names, before any waypoint.
      bool names = true;
      for (char ch : line) names = names && (std::isalpha(static_cast<unsigned char>(ch)) || ch == '_' || ch == ',' || ch == ' ');
      if (names) continue;
    }
    if (!numeric || values.size() < 2 || values.size() > 3) {
      std::string shown = line.size() > 60 ? line.substr(0, 60) + "..." : line;
      for (char& ch : shown)
        if (static_cast<unsigned char>(ch) < 0x20 || ch == 0x7f) ch = '?';  // one line, printable
      throw PathError(file + ":" + std::to_string(number) + ": expected x,y[,z] in mm; got '" + shown + "'");
    }
    if (path.size() >= kMaxWaypoints) throw PathError(file + ": more than " + std::to_string(kMaxWaypoints) + " waypoints");
    for (double v : values)
      if (std::abs(v) > 1e6)
        throw PathError(file + ":" + std::to_string(number) + ": a coordinate beyond 1e6 mm");
    path.emplace_back(values[0] * 1e-3, values[1] * 1e-3, values.size() == 3 ? values[2] * 1e-3 : 0.0);
  }
  if (path.size() < 2) throw PathError(file + ": a path needs at least two waypoints");
  return relative_to_start(path);
}

Path relative_to_start(Path path) {
  if (path.empty()) return path;
  const Eigen::Vector3d start = path.front();
  for (Eigen::Vector3d& p : path) p -= start;
  return path;
}

Path resample(const Path& path, double spacing) { return resample(path, spacing, nullptr); }

Path resample(const Path& path, double spacing, std::vector<int>* vertices) {
  require_positive(spacing, "waypoint spacing");
  if (vertices) vertices->clear();
  if (path.empty()) return path;
  Path out{path.front()};
  if (vertices) vertices->push_back(0);
  for (std::size_t i = 1; i < path.size(); ++i) {
    const Eigen::Vector3d a = path[i - 1], b = path[i];
    const double length = (b - a).norm();
    if (length == 0) continue;
    const int n = static_cast<int>(std::ceil(length / spacing - 1e-9));
    for (int k = 1; k <= n; ++k) out.push_back(a + (b - a) * (static_cast<double>(k) / n));
    if (vertices) vertices->push_back(static_cast<int>(out.size()) - 1);
  }
  return out;
}

namespace {
// The corners of the bounding box in x and y.
std::pair<Eigen::Vector2d, Eigen::Vector2d> box_xy(const Path& path) {
  if (path.empty()) return {Eigen::Vector2d::Zero(), Eigen::Vector2d::Zero()};
  Eigen::Vector2d lo = path.front().head<2>(), hi = lo;
  for (const auto& p : path) lo = lo.cwiseMin(p.head<2>()), hi = hi.cwiseMax(p.head<2>());
  return {lo, hi};
}
}  // namespace

Eigen::Vector2d extent_xy(const Path& path) {
  const auto [lo, hi] = box_xy(path);
  return hi - lo;
}

Eigen::Vector2d centre_xy(const Path& path) {
  const auto [lo, hi] = box_xy(path);
  return (lo + hi) / 2;
}

double distance_to_path(const Path& path, const Eigen::Vector3d& p) {
  if (path.empty()) return INFINITY;
  double best = (p - path.front()).norm();
  for (std::size_t i = 1; i < path.size(); ++i) {
    const Eigen::Vector3d a = path[i - 1], ab = path[i] - a;
    const double len2 = ab.squaredNorm();
    const double t = len2 > 0 ? std::clamp((p - a).dot(ab) / len2, 0.0, 1.0) : 0.0;
    best = std::min(best, (p - (a + t * ab)).norm());
  }
  return best;
}

}  // namespace ijpf::control
