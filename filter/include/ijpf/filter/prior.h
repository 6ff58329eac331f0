// The prior distribution of inverse Jacobians (paper, section III-C): an independent Gaussian per
// entry, made offline from a simulation of the hand, and its file format (docs/prior-format.md).
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <stdexcept>
#include <string>
#include <vector>

namespace ijpf::filter {

// A malformed prior file or prior: the message names the file, the field and what was expected,
// on one line.
class PriorError : public std::runtime_error {
 public:
  explicit PriorError(const std::string& message);  // made one line (io.h, one_line)
};

struct Prior {
  // actuators x pose_dims. Entry (a, j): actuator a's move in rad per unit POM change along pose
  // dimension j (m for j = 0..2, the x, y, z of the camera frame; rad for j = 3..5, the rotation
  // vector).
  Eigen::MatrixXd mean;
  Eigen::MatrixXd std;  // same shape, every entry > 0

  // Metadata.
  std::string hand;                    // the hand description the prior was made from
  int64_t samples = 0;                 // simulated hand-object systems behind it (0: synthetic)
  std::vector<std::string> actuators;  // one name per row, e.g. thumb, right, left
  std::string generator;               // what made it (free text: command, seed)

  int actuator_count() const { return static_cast<int>(mean.rows()); }
  int pose_dims() const { return static_cast<int>(mean.cols()); }
};

// The largest mean or std a prior entry may have (actuator rad per POM m, or per rad).
constexpr double kMaxPriorEntry = 1e6;

// Throws PriorError naming `source` when shapes disagree, a value is not finite, a std <= 0, an
// entry exceeds kMaxPriorEntry, pose_dims is not 3 or 6, or the actuator names do not match the
// rows.
void validate_prior(const Prior& prior, const std::string& source);

// Reads and validates a prior file; every error names the file and the field.
Prior load_prior(const std::string& path);
// The same from text (source names it in errors).
Prior parse_prior(const std::string& json_text, const std::string& source);
std::string prior_to_json(const Prior& prior);
// Writes to a temporary file beside `path`, then renames: a reader never sees half a file.
void save_prior(const Prior& prior, const std::string& path);

// Streaming mean and standard deviation per entry (Welford; merge() combines the accumulators of
// several threads exactly as if one had seen every sample, Chan et al.).
class PriorAccumulator {
 public:
  PriorAccumulator(int actuators, int pose_dims);
  void add(const Eigen::MatrixXd& jinv);
  void merge(const PriorAccumulator& other);
  int64_t count() const { return count_; }
  Eigen::MatrixXd mean() const { return mean_; }
  // Sample standard deviation (n - 1); needs count() >= 2.
  Eigen::MatrixXd std() const;

 private:
  int64_t count_ = 0;
  Eigen::MatrixXd mean_;
  Eigen::MatrixXd m2_;
};

}  // namespace ijpf::filter
