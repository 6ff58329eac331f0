// Goal paths for the POM: polylines of waypoints in metres, relative to the POM's start (the
// first waypoint is the origin), in the camera frame (OpenCV axes: x right, y down in the image,
// z along the palm normal). Shapes lie in the plane z = 0, parallel to the palm, drawn upright as
// the in-palm camera sees them (up in a letter is -y).
#pragma once

#include <Eigen/Core>
#include <cstddef>
#include <stdexcept>
#include <string>
#include <vector>

namespace ijpf::control {

using Path = std::vector<Eigen::Vector3d>;

// Bad path input: an unknown character, a malformed CSV line, a non-positive size.
class PathError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// Text in a single-stroke font: A-Z (either case), 0-9 and space; letters `height` tall (m), each
// about two thirds as wide, one sixth of a height apart. The strokes of each glyph and the
// glyphs are joined by straight moves (the POM cannot lift off like a pen).
Path text_path(const std::string& text, double height);
// The characters text_path knows.
bool font_has(char c);

// A heart (the classic parametric curve), `width` x `height` (m), starting and ending at the dip
// between its lobes, clockwise as the camera sees it.
Path heart_path(double width, double height, int points = 120);
// A star outline with `tips` points, `diameter` across its tips (m), inner radius `inner_ratio`
// of the outer; it starts at the top tip.
Path star_path(double diameter, int tips = 5, double inner_ratio = 0.4);
// Brushing: `strokes` back-and-forth strokes `length` long along x, each pass `pitch` further
// along y (m).
Path brush_path(double length, double pitch, int strokes);
// The most waypoints a path may have, as given (a CSV file) and as resampled for a run.
constexpr std::size_t kMaxWaypoints = 200000;

// A path from a CSV file: one waypoint per line, x,y[,z] in millimetres relative to the start;
// blank lines and lines starting with '#' skipped; a header line of names allowed first.
// Throws PathError naming the file and line, also for more than kMaxWaypoints waypoints.
Path csv_path(const std::string& file);

// Moves the path so its first waypoint is the origin.
Path relative_to_start(Path path);
// Adds waypoints along each segment so none is longer than `spacing` (m); the original vertices
// (corners) stay.
Path resample(const Path& path, double spacing);
// The same, and in `vertices` the index in the result of each of the path's own vertices (its
// defining points: segment ends, corners, a curve's samples), a vertex repeated in place once.
Path resample(const Path& path, double spacing, std::vector<int>* vertices);
// Width and height of the path's bounding box in x and y (m).
Eigen::Vector2d extent_xy(const Path& path);
// The centre of that bounding box (m).
Eigen::Vector2d centre_xy(const Path& path);
// Distance from a point to the polyline (m).
double distance_to_path(const Path& path, const Eigen::Vector3d& p);

}  // namespace ijpf::control
