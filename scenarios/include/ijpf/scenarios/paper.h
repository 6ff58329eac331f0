// The seed paper's figures that runs are set beside: Table II (stepwise error per axis, mean and
// std over the steps of one trial, mm), section IV-D's waypoint error over the ICRA letters and
// section IV-A's identification iterations. Each row names the shipped scenario that reproduces it.
#pragma once

#include <string>

namespace ijpf::scenarios {

struct PaperRow {
  const char* file;      // the scenario file's stem (scenarios/<file>.yaml)
  const char* name;      // its `name` (metrics.json's "scenario")
  const char* label;     // Table II's row
  double mean[3], std[3];
  bool icra;             // one of the "ICRA" letters (section IV-D's waypoint error is over these)
};
inline constexpr PaperRow kTableII[] = {
    {"icra_i", "icra-I", "I", {0.773, 0.272, 0.255}, {0.406, 0.192, 0.115}, true},
    {"icra_c", "icra-C", "C", {0.357, 0.098, 0.271}, {0.243, 0.084, 0.176}, true},
    {"icra_r", "icra-R", "R", {0.358, 0.397, 0.325}, {0.238, 0.253, 0.239}, true},
    {"icra_a", "icra-A", "A", {0.511, 0.207, 0.242}, {0.27, 0.13, 0.108}, true},
    {"heart_big", "heart-big", "Big Heart", {0.515, 0.341, 0.215}, {0.343, 0.189, 0.121}, false},
    {"heart_small", "heart-small", "Small Heart", {0.314, 0.212, 0.174}, {0.19, 0.192, 0.099}, false},
    {"star_pear", "star-pear", "Star", {0.787, 0.3, 0.199}, {0.454, 0.19, 0.116}, false},
    {"brush", "brush", "Brush", {0.456, 0.771, 0.23}, {0.285, 0.258, 0.175}, false},
};
inline constexpr double kPaperWaypointMm[2] = {0.453, 0.242};  // section IV-D, "ICRA": mean, std
inline constexpr double kPaperIdentification[2] = {5.43, 2.77}; // section IV-A, iterations: mean, std

// The Table II row a scenario reproduces, by its file stem or its name; null if none.
inline const PaperRow* paper_row(const std::string& stem_or_name) {
  for (const PaperRow& r : kTableII)
    if (stem_or_name == r.file || stem_or_name == r.name) return &r;
  return nullptr;
}

}  // namespace ijpf::scenarios
