#include "ijpf/control/follower.h"

#include <cmath>
#include <stdexcept>

namespace ijpf::control {

const char* to_string(FollowStatus s) {
  switch (s) {
    case FollowStatus::kMoving: return "moving";
    case FollowStatus::kReached: return "reached";
    case FollowStatus::kWaiting: return "waiting";
    case FollowStatus::kDone: return "done";
    case FollowStatus::kTagLost: return "tag_lost";
  }
  return "?";
}

PathFollower::PathFollower(const Eigen::MatrixXd& jinv, Path waypoints, const FollowerSettings& s)
    : waypoints_(std::move(waypoints)), s_(s) {
  if (jinv.cols() != 3 && jinv.cols() != 6)
    throw std::invalid_argument("follower: J^+ must have 3 or 6 columns (pose dims); got " +
                                std::to_string(jinv.cols()));
  if (jinv.rows() < 1) throw std::invalid_argument("follower: J^+ has no actuator rows");
  if (!jinv.allFinite()) throw std::invalid_argument("follower: J^+ is not finite");
  if (waypoints_.empty()) throw std::invalid_argument("follower: no waypoints");
  for (const auto& w : waypoints_)
    if (!w.allFinite()) throw std::invalid_argument("follower: a waypoint is not finite");
  if (!(s.tolerance > 0)) throw std::invalid_argument("follower: tolerance must be > 0");
  if (s.max_steps_per_waypoint < 1) throw std::invalid_argument("follower: max_steps_per_waypoint must be >= 1");
  if (!(s.max_actuator_step > 0)) throw std::invalid_argument("follower: max_actuator_step must be > 0");
  if (s.max_lost_steps < 0) throw std::invalid_argument("follower: max_lost_steps must be >= 0");
  if (!(s.grip_floor >= 0) || !std::isfinite(s.grip_floor)) throw std::invalid_argument("follower: grip_floor must be >= 0");
  if (!(s.grip_gain > 0) || !std::isfinite(s.grip_gain)) throw std::invalid_argument("follower: grip_gain must be > 0");
  if (!(s.grip_ceiling >= 0) || !std::isfinite(s.grip_ceiling))
    throw std::invalid_argument("follower: grip_ceiling must be >= 0");
  if (s.grip_ceiling > 0 && s.grip_ceiling <= s.grip_floor)
    throw std::invalid_argument("follower: grip_ceiling must be above grip_floor");
  if (s.settle_max_steps < 1) throw std::invalid_argument("follower: settle_max_steps must be >= 1");
  if (!(s.settle_tolerance >= 0) || s.settle_tolerance > s.tolerance)
    throw std::invalid_argument("follower: settle_tolerance must be between 0 (off) and the tolerance");
  jinv_position_ = jinv.leftCols(3);
  settle_.assign(waypoints_.size(), 0);
}

void PathFollower::settle_at(const std::vector<int>& indices) {
  if (!(s_.settle_tolerance > 0)) throw std::invalid_argument("follower: settle_at needs a settle_tolerance > 0");
  for (int i : indices) {
    if (i < 0 || i >= static_cast<int>(waypoints_.size()))
      throw std::invalid_argument("follower: settle point " + std::to_string(i) + " is not a waypoint (0 to " +
                                  std::to_string(waypoints_.size() - 1) + ")");
    settle_[static_cast<std::size_t>(i)] = 1;
  }
}

bool PathFollower::set_jinv(const Eigen::MatrixXd& jinv) {
  if (jinv.rows() != jinv_position_.rows() || (jinv.cols() != 3 && jinv.cols() != 6) || !jinv.allFinite()) return false;
  jinv_position_ = jinv.leftCols(3);
  return true;
}

Eigen::VectorXd PathFollower::command(const Eigen::Vector3d& delta) const {
  return jinv_position_ * delta;  // equation 10
}

int PathFollower::waypoints_reached() const {
  int n = 0;
  for (const auto& r : results_) n += r.reached;
  return n;
}

FollowStep PathFollower::step(const std::optional<Eigen::Vector3d>& pom, const Eigen::VectorXd& efforts) {
  const bool guard = s_.grip_floor > 0 || s_.grip_ceiling > 0;
  if (guard && (efforts.size() != jinv_position_.rows() || !efforts.allFinite()))
    throw std::invalid_argument("follower: the grip guard needs " + std::to_string(jinv_position_.rows()) +
                                " finite actuator loads, got " + std::to_string(efforts.size()));
  FollowStep out;
  out.du = Eigen::VectorXd::Zero(jinv_position_.rows());
  if (done()) {
    out.status = stopped_ ? FollowStatus::kTagLost : FollowStatus::kDone;
    out.waypoint = std::min<int>(index_, static_cast<int>(waypoints_.size()) - 1);
    out.goal = waypoints_[out.waypoint];
    return out;
  }
  out.waypoint = index_;
  out.goal = waypoints_[index_];
  if (!pom || !pom->allFinite()) {
    // Algorithm 2 samples the POM every step; without it, hold still and wait.
    if (++lost_ > s_.max_lost_steps) {
      stopped_ = true;
      out.status = FollowStatus::kTagLost;
    } else {
      out.status = FollowStatus::kWaiting;
    }
    return out;
  }
  lost_ = 0;
  // The grip guard's tests: the slackest actuator's load below the floor, or else the tightest's
  // above the ceiling.
  Eigen::Index slackest = 0, tightest = 0;
  const double least = guard ? efforts.minCoeff(&slackest) : 0.0;
  const double most = guard ? efforts.maxCoeff(&tightest) : 0.0;
  const bool gripping = s_.grip_floor > 0 && least < s_.grip_floor;
  const bool squeezing = !gripping && s_.grip_ceiling > 0 && most > s_.grip_ceiling;
  const bool guarded = gripping || squeezing;
  // While the grip guard holds the depth free, a waypoint is reached in x and y.
  auto distance = [&](const Eigen::Vector3d& goal) {
    Eigen::Vector3d d = goal - *pom;
    if (guarded) d.z() = 0;
    return d.norm();
  };
  // Line 2 of Algorithm 2: within the tolerance, on to the next waypoint (possibly several in one
  // step when they are closer together than the tolerance).
  // A settle point is reached at the plain tolerance while the guard holds (pressing the last
  // part of the way into a corner with a tendon under the floor is what loses the grip) and
  // after settle_max_steps steps at it (a corner the object jams short of).
  auto tolerance = [&](int i) {
    return guarded || steps_ >= s_.settle_max_steps ? s_.tolerance : tolerance_at(i);
  };
  while (index_ < static_cast<int>(waypoints_.size()) &&
         (distance(waypoints_[index_]) <= tolerance(index_) || steps_ >= s_.max_steps_per_waypoint)) {
    WaypointResult r;
    r.index = index_;
    r.reached = distance(waypoints_[index_]) <= tolerance(index_);
    r.xy_only = r.reached && (waypoints_[index_] - *pom).norm() > tolerance(index_);
    r.steps = steps_;
    r.goal = waypoints_[index_];
    r.pom = *pom;
    results_.push_back(r);
    ++index_;
    steps_ = 0;
    out.status = FollowStatus::kReached;
  }
  if (done()) {
    out.status = FollowStatus::kDone;
    return out;
  }
  out.waypoint = index_;
  out.goal = waypoints_[index_];
  Eigen::VectorXd du;
  if (!guarded) {
    du = command(out.goal - *pom);  // equation 10
  } else {
    du = guarded_command(out.goal - *pom, efforts, gripping ? slackest : tightest, gripping);
    out.grip = true;
  }
  const double largest = du.cwiseAbs().maxCoeff();
  if (largest > s_.max_actuator_step) du *= s_.max_actuator_step / largest;
  out.du = du;
  if (out.status != FollowStatus::kReached) out.status = FollowStatus::kMoving;
  ++steps_;
  return out;
}

Eigen::VectorXd PathFollower::guarded_command(const Eigen::Vector3d& delta, const Eigen::VectorXd& efforts,
                                              Eigen::Index k, bool floor) const {
  Eigen::Vector3d xy = delta;
  xy.z() = 0;
  // The actuator direction J^+ says moves the POM along z alone, signed to wind actuator k in.
  Eigen::VectorXd wind = jinv_position_.col(2);
  if (wind.norm() > 0) wind.normalize();
  if (wind[k] < 0) wind = -wind;
  const Eigen::VectorXd du_xy = command(xy);
  double amount = 0;
  if (floor) {
    // Enough of it that no actuator under the floor that it winds lets out (what x-y asks of it
    // is cancelled), and then some to wind the slackest in.
    for (Eigen::Index i = 0; i < du_xy.size(); ++i)
      if (efforts[i] < s_.grip_floor && wind[i] > 1e-6) amount = std::max(amount, -du_xy[i] / wind[i]);
    amount += s_.grip_gain * (s_.grip_floor - efforts[k]);
    return du_xy + amount * wind;
  }
  // The ceiling, the other way round: enough of the direction reversed that no actuator over
  // the ceiling that it lets out winds further, and then some to let the tightest out.
  for (Eigen::Index i = 0; i < du_xy.size(); ++i)
    if (efforts[i] > s_.grip_ceiling && wind[i] > 1e-6) amount = std::max(amount, du_xy[i] / wind[i]);
  amount += s_.grip_gain * (efforts[k] - s_.grip_ceiling);
  return du_xy - amount * wind;
}

}  // namespace ijpf::control
