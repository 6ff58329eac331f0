// Where a run's wall time goes: named parts (physics, the palm view's render, tracking, the
// estimator, the recorders) timed by scopes placed where the work is done, summed per part.
// Off unless a bench turns it on (`ijpf bench run`); off, a scope costs one relaxed atomic load.
// The totals are the loop thread's: a part timed inside another (the outside view inside the
// recorders) is counted in both, and the bench says which nest.
#pragma once

#include <array>
#include <atomic>
#include <chrono>

namespace ijpf::hal::profile {

enum class Part {
  kPhysics,        // the twin's physics steps (the grasp's and the control periods')
  kPalmRender,     // rendering the in-palm camera's frame
  kOutsideRender,  // rendering the outside view (for the video only)
  kTrack,          // AprilTag detection and pose of the POM
  kEstimator,      // the estimator's updates
  kRecorders,      // the observers: path.csv, metrics, the plot, the video (its outside view included)
  kCount
};
const char* name(Part part);

struct Totals {
  std::array<double, static_cast<int>(Part::kCount)> seconds{};
  std::array<long, static_cast<int>(Part::kCount)> calls{};
  double operator[](Part p) const { return seconds[static_cast<int>(p)]; }
  long count(Part p) const { return calls[static_cast<int>(p)]; }
  Totals operator-(const Totals& o) const;
};

void enable(bool on);
bool enabled();
void reset();
Totals totals();
void add(Part part, double seconds);

class Scope {
 public:
  explicit Scope(Part part) : part_(part), on_(enabled()) {
    if (on_) t0_ = std::chrono::steady_clock::now();
  }
  ~Scope() {
    if (on_) add(part_, std::chrono::duration<double>(std::chrono::steady_clock::now() - t0_).count());
  }
  Scope(const Scope&) = delete;
  Scope& operator=(const Scope&) = delete;

 private:
  Part part_;
  bool on_;
  std::chrono::steady_clock::time_point t0_;
};

}  // namespace ijpf::hal::profile
