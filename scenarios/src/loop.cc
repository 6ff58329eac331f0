#include "ijpf/scenarios/loop.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <optional>
#include <stdexcept>

#include "ijpf/hal/profile.h"
#include "ijpf/hal/stop.h"

namespace ijpf::scenarios {

const char* to_string(StageStatus s) {
  switch (s) {
    case StageStatus::kOk: return "ok";
    case StageStatus::kTagLost: return "tag_lost";
    case StageStatus::kSlipped: return "slipped";
    case StageStatus::kHandError: return "hand_error";
    case StageStatus::kStopped: return "stopped";
    case StageStatus::kNotConverged: return "not_converged";
  }
  return "?";
}

std::string stopped_text(const Outcome& o) {
  if (o.ok()) return "";
  return o.status == StageStatus::kStopped ? std::string(hal::stop_signal_name()) : o.message;
}

Outcome HandLoop::sense() {
  if (hal::stop_requested())
    return {StageStatus::kStopped, std::string("stopped by ") + hal::stop_signal_name() + ": torque off"};
  // Into the spare sample first: a failed read leaves the last good one as it was.
  if (windowed_) {
    if (const cv::Rect window = tracker_.search_region(); !window.empty()) hand_.request_region(window);
  }
  if (hal::Status st = hand_.read(&next_.reading, &next_.frame); !st.ok()) return {StageStatus::kHandError, st.message};
  auto track = [&] {
    const hal::profile::Scope timed(hal::profile::Part::kTrack);
    next_.track = next_.frame.region.empty() ? tracker_.track(next_.frame.image)
                                             : tracker_.track_window(next_.frame.image, next_.frame.region);
  };
  track();
  next_.windowed = !next_.frame.region.empty();
  next_.window_missed = next_.windowed && !next_.track.has_corners;
  if (next_.window_missed) {
    // Not in the window: the whole image (what a whole frame would have shown).
    if (hal::Status st = hand_.read(nullptr, &next_.frame); !st.ok()) return {StageStatus::kHandError, st.message};
    track();
  }
  std::swap(now_.reading, next_.reading);
  std::swap(now_.frame, next_.frame);
  std::swap(now_.track, next_.track);
  now_.windowed = next_.windowed;
  now_.window_missed = next_.window_missed;
  now_.pom.reset();
  if (now_.track.ok()) now_.pom = now_.track.X_CP.translation();
  notify([&](Observer& o) { o.on_sample(now_); });
  return {};
}

Outcome HandLoop::write(const Eigen::VectorXd& goals) {
  if (hal::Status st = hand_.write(goals); !st.ok()) return {StageStatus::kHandError, st.message};
  return {};
}

Identification identify(HandLoop& loop, filter::Estimator& est, filter::Rng& rng, const IdentifySettings& s,
                        int reidentification) {
  Identification id;
  id.reidentification = reidentification;
  id.estimator = est.name();
  auto finish = [&](Outcome o) {
    id.outcome = std::move(o);
    id.iterations = est.iterations();
    id.converged = est.converged();
    id.jinv = est.estimate();
    id.spread = est.spread();
    if (id.outcome.ok() && !id.held.empty()) id.held_out_error = filter::prediction_error(id.jinv, id.held);
    loop.notify([&](Observer& ob) { ob.on_identified(id); });
    return id;
  };
  if (Outcome o = loop.sense(); !o.ok()) return finish(o);
  Eigen::VectorXd goals = loop.now().reading.positions;
  id.home = goals;  // exploration stays within +-explore_rad of here
  const int actuators = static_cast<int>(goals.size());
  int made = 0;
  // One exploratory move: the outcome of the hand, and in `rec` the goals and the move (when the
  // tag was seen before and after it).
  auto explore = [&](ExploreRecord* rec, bool held_out) -> Outcome {
    const Eigen::VectorXd before = loop.now().reading.positions;
    const std::optional<Eigen::Vector3d> p0 = loop.now().pom;
    // Each actuator to a random goal within +-explore_rad of where identification began: moves
    // of up to twice that, and no random walk away from the grasp. A move shorter than
    // min_move_ratio * explore_rad (norm over the actuators) is drawn again: a short move's POM
    // change is mostly tracker noise and tells the estimator little.
    const Eigen::VectorXd from = goals;
    for (int draw = 0; draw < 100; ++draw) {
      for (int a = 0; a < actuators; ++a) goals[a] = id.home[a] + s.explore_rad * (2 * rng.uniform() - 1);
      if ((goals - from).norm() >= s.min_move_ratio * s.explore_rad) break;
    }
    // MOVEHAND of Algorithm 1: the move, then settle_periods of holding the same goals, so the
    // POM is sampled once the fingers and the object have come to rest.
    for (int k = 0; k <= s.settle_periods; ++k)
      if (Outcome o = loop.write(goals); !o.ok()) return o;
    if (Outcome o = loop.sense(); !o.ok()) return o;
    rec->index = ++made;
    rec->reidentification = reidentification;
    rec->held_out = held_out;
    rec->goals = goals;
    const Sample& now = loop.now();
    if (!p0 || !now.pom) return {};
    filter::Move m;
    m.u = now.reading.positions - before;  // the move the encoders saw
    m.chi_delta = *now.pom - *p0;
    if (est.pose_dims() == 6) {
      m.chi_delta.conservativeResize(6);
      m.chi_delta.tail(3).setZero();
    }
    rec->move = m;
    return {};
  };
  int given = 0;  // moves given to the estimator: bounded whatever it makes of them
  while (given < s.max_iterations && !est.converged()) {
    ExploreRecord rec;
    if (Outcome o = explore(&rec, false); !o.ok()) return finish(o);
    if (!rec.move) {
      loop.notify([&](Observer& ob) { ob.on_explore(rec); });
      if (++id.lost_moves > s.max_lost_moves)
        return finish({StageStatus::kTagLost, (reidentification ? "re-identification " + std::to_string(reidentification)
                                                                 : std::string("identification")) +
                                                  ": the tag was lost on more than " + std::to_string(s.max_lost_moves) +
                                                  " moves"});
      continue;
    }
    const auto t0 = std::chrono::steady_clock::now();
    {
      const hal::profile::Scope timed(hal::profile::Part::kEstimator);
      rec.report = est.update(*rec.move);
    }
    id.filter_seconds += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    ++given;
    if (rec.report.status == filter::Status::kOk) id.used.push_back(*rec.move);
    else ++id.rejected_moves;
    loop.notify([&](Observer& ob) { ob.on_explore(rec); });
  }
  while (static_cast<int>(id.held.size()) < s.held_out && id.lost_moves <= s.max_lost_moves) {
    ExploreRecord rec;
    if (Outcome o = explore(&rec, true); !o.ok()) return finish(o);
    loop.notify([&](Observer& ob) { ob.on_explore(rec); });
    if (rec.move) id.held.push_back(*rec.move);
    else ++id.lost_moves;
  }
  return finish({});
}

filter::Prior belief_from(const Eigen::MatrixXd& jinv, const Eigen::MatrixXd& spread) {
  filter::Prior belief;
  belief.mean = jinv;
  const double scale = jinv.size() ? jinv.cwiseAbs().maxCoeff() : 0.0;
  if (spread.rows() == jinv.rows() && spread.cols() == jinv.cols() && spread.allFinite())
    belief.std = spread.cwiseMax(1e-3 * scale).cwiseMax(1e-6);
  else
    belief.std = Eigen::MatrixXd::Constant(jinv.rows(), jinv.cols(), std::max(0.1 * scale, 1e-6));
  return belief;
}

FollowResult follow(HandLoop& loop, const Eigen::MatrixXd& jinv, const Shape& shape, const Eigen::VectorXd& home,
                    const FollowSettings& s, filter::Estimator* online, const Reidentify* reid) {
  FollowResult out;
  out.reidentify = reid != nullptr;
  if (reid) {
    if (!reid->rng) throw std::invalid_argument("follow: re-identification needs a random generator for its moves");
    if (jinv.cols() != 3) throw std::invalid_argument("follow: re-identification needs a J^+ of the POM's position (actuators x 3)");
    if (reid->prior_std.rows() != jinv.rows() || reid->prior_std.cols() != 3 || !(reid->prior_std.array() > 0).all())
      throw std::invalid_argument("follow: re-identification needs the prior's std, actuators x 3, every entry > 0");
  }
  filter::PredictionTrigger trigger(s.trigger);  // throws on bad settings, before anything moves
  // The trigger's steps, kept whole to judge a re-identified J^+ by.
  std::optional<filter::StepWindow> recent;
  if (reid) recent.emplace(static_cast<int>(jinv.rows()), 3, s.trigger.window);
  if (online) {
    out.online = online->name();
    if (online->actuators() != jinv.rows() || online->pose_dims() != 3)
      throw std::invalid_argument("follow: the online estimator must be actuators x 3 (the POM's position is what is measured)");
  }
  PathPlan plan;
  auto end = [&](Outcome o, std::string stopped) {
    out.outcome = std::move(o);
    out.stopped = std::move(stopped);
    loop.notify([&](Observer& ob) { ob.on_path_end(out); });
    return out;
  };
  // Bad J^+, shape or settings are the caller's error, found before anything moves.
  if (shape.waypoints.empty()) throw std::invalid_argument("follow: the shape has no waypoints");
  const control::PathFollower validate(jinv, shape.waypoints, s.follower);
  (void)validate;
  // Algorithm 2 along the path, from where identification began.
  Eigen::VectorXd goals = home;
  if (Outcome o = loop.write(goals); !o.ok()) return end(o, stopped_text(o));
  if (Outcome o = loop.sense(); !o.ok()) return end(o, stopped_text(o));
  if (!loop.now().pom) {
    const std::string m = "control: the tag is not in view at the start of the path";
    return end({StageStatus::kTagLost, m}, m);
  }
  goals = loop.now().reading.positions;
  const Eigen::Vector3d start = *loop.now().pom;
  // The goal path, absolute, and before it (centred) the approach from the start to the shape's
  // first point, which the follower follows but the metrics leave out.
  Eigen::Vector3d offset = Eigen::Vector3d::Zero();
  if (s.centre) offset.head<2>() = -control::centre_xy(shape.waypoints);
  for (const auto& p : shape.waypoints) plan.waypoints.push_back(start + offset + p);
  plan.defining = shape.defining;
  control::Path approach;
  if (offset.norm() > 0) approach = control::resample({start, plan.waypoints.front()}, s.spacing);
  if (approach.size() >= 2) {
    approach.pop_back();               // the shape's first point
    approach.erase(approach.begin());  // where the POM is
  } else {
    approach.clear();  // the shape begins where the POM is
  }
  plan.approach = static_cast<int>(approach.size());
  plan.followed = approach;
  plan.followed.insert(plan.followed.end(), plan.waypoints.begin(), plan.waypoints.end());
  control::PathFollower follower(jinv, plan.followed, s.follower);
  if (s.follower.settle_tolerance > 0) {  // the shape's segment ends, not the approach's points
    std::vector<int> ends;
    for (int i : plan.defining) ends.push_back(i + plan.approach);
    follower.settle_at(ends);
  }
  loop.notify([&](Observer& ob) { ob.on_path_start(plan); });

  auto shape_results = [&] {
    out.results.clear();
    for (control::WaypointResult r : follower.results())
      if (r.index >= plan.approach) {
        r.index -= plan.approach;
        out.results.push_back(r);
      }
  };
  const int max_steps = static_cast<int>(plan.followed.size()) * (s.follower.max_steps_per_waypoint + 1) + 100;
  const bool guard = s.follower.grip_floor > 0 || s.follower.grip_ceiling > 0;
  Eigen::MatrixXd in_use = jinv;  // the J^+ the follower steers with
  Eigen::VectorXd u_before(jinv.rows()), du(jinv.rows()), chi = Eigen::VectorXd::Zero(3);
  std::optional<Eigen::Vector3d> pom_before;
  int waypoint = 0;  // of the followed path, as the last step saw it
  // Re-identification: Algorithm 1 again from the current belief, then back to where the path
  // was. Its outcome: kOk, or why the path has to stop.
  auto reidentify = [&]() -> Outcome {
    Reidentified r;
    r.step = out.steps;
    r.waypoint = waypoint - plan.approach;
    r.prediction_error = trigger.fired_error();
    const int k = static_cast<int>(out.reidentifications.size()) + 1;
    const Eigen::VectorXd hold = goals;
    filter::Prior belief;
    belief.mean = in_use;
    belief.std = reid->prior_std;
    filter::KalmanSettings exact;
    exact.sigma = reid->sigma;
    filter::KalmanJacobian est(belief, exact, reid->convergence);
    IdentifySettings is = reid->identify;
    is.held_out = 0;
    is.max_lost_moves = reid->max_lost_moves;
    const Identification rid = identify(loop, est, *reid->rng, is, k);
    r.moves = rid.iterations;
    r.tag_lost = rid.outcome.status == StageStatus::kTagLost;
    r.converged = rid.outcome.ok() && rid.converged && rid.jinv.allFinite();
    r.error_in_use = recent->relative_error(in_use);
    r.error_new = r.converged ? recent->relative_error(rid.jinv) : std::numeric_limits<double>::quiet_NaN();
    if (r.converged) {
      r.jinv_change = (rid.jinv - in_use).norm() / in_use.norm();
      // Exploration (small moves both ways around one point) and the path (steps one way along a
      // stroke) can see the grasp differently: the path's own steps judge.
      r.adopted = !reid->only_if_better || r.error_new < r.error_in_use;
    }
    if (r.adopted && follower.set_jinv(rid.jinv)) {
      in_use = rid.jinv;
      if (online) online->restart(belief_from(rid.jinv, rid.spread));
    } else {
      r.adopted = false;
    }
    out.reidentifications.push_back(r);
    loop.notify([&](Observer& ob) { ob.on_reidentified(r); });
    if (!rid.outcome.ok() && !r.tag_lost) {  // a hand error or a stop request
      Outcome o = rid.outcome;
      o.message = "re-identification " + std::to_string(k) + ": " + o.message;
      return o;
    }
    // Back to where the path was, held as an exploratory move is, so the POM has settled.
    goals = hold;
    for (int p = 0; p <= is.settle_periods; ++p)
      if (Outcome o = loop.write(goals); !o.ok()) return o;
    return loop.sense();
  };
  while (!follower.done() && out.steps < max_steps) {
    const Sample& now = loop.now();
    // The grip guard reads the actuators' loads: a backend that stops reporting them is a
    // hand error, not a reason to steer blind.
    if (guard && (now.reading.efforts.size() != now.reading.positions.size() || !now.reading.efforts.allFinite())) {
      shape_results();
      const std::string m = "control: the grip guard needs " + std::to_string(now.reading.positions.size()) +
                            " finite actuator loads; the " + loop.hand().name() + " hand reported " +
                            std::to_string(now.reading.efforts.size()) + (now.reading.efforts.allFinite() ? "" : ", not all finite");
      return end({StageStatus::kHandError, m}, m);
    }
    const control::FollowStep st = follower.step(now.pom, now.reading.efforts);
    StepRecord rec;
    rec.step = out.steps;
    rec.sample = &now;
    rec.follow = &st;
    rec.goals = &goals;
    rec.on_shape = st.waypoint >= plan.approach;
    rec.prediction_error = trigger.error();
    rec.reidentifications = static_cast<int>(out.reidentifications.size());
    waypoint = st.waypoint;
    std::string stop;
    StageStatus why = StageStatus::kOk;
    if (st.status == control::FollowStatus::kTagLost) {
      why = StageStatus::kTagLost;
      stop = "the tag stayed lost for " + std::to_string(s.follower.max_lost_steps) + " steps (" + now.track.reason + ")";
    } else if (!follower.done()) {
      // Safety: the POM far from every part of the goal path means the object slipped or fell.
      const double d = now.pom ? control::distance_to_path(plan.followed, *now.pom) : 0.0;
      if (d > s.abort_distance) {
        why = StageStatus::kSlipped;
        stop = "the POM is " + std::to_string(1e3 * d) + " mm from the goal path: the object slipped or fell";
      }
    }
    rec.applied = why == StageStatus::kOk && !follower.done();
    loop.notify([&](Observer& ob) { ob.on_step(rec); });
    if (!rec.applied) {
      shape_results();
      if (why != StageStatus::kOk) return end({why, stop}, stop);
      break;
    }
    // Goals are kept within the range around the start that the backend allows.
    goals += st.du;
    for (int a = 0; a < goals.size(); ++a) goals[a] = std::clamp(goals[a], home[a] - s.range, home[a] + s.range);
    ++out.steps;
    if (Outcome o = loop.write(goals); !o.ok()) {
      shape_results();
      return end(o, stopped_text(o));
    }
    // The step as a measured move (`now` is replaced by sense()): for the trigger and the online
    // estimator.
    u_before = now.reading.positions;
    pom_before = now.pom;
    if (Outcome o = loop.sense(); !o.ok()) {
      shape_results();
      return end(o, stopped_text(o));
    }
    const Sample& after = loop.now();
    if (!pom_before || !after.pom || (*after.pom - *pom_before).norm() < s.online_min_move) {
      if (online) ++out.online_skipped;
      continue;
    }
    chi = *after.pom - *pom_before;
    du = after.reading.positions - u_before;
    // Predicted with the J^+ that chose the step (a J^+ of position and rotation is not measured).
    const bool fired = in_use.cols() == 3 && trigger.observe(in_use, du, chi);
    if (recent) recent->push(du, chi);
    if (online) {
      const filter::StepReport rep = online->update(du, chi);
      if (rep.status == filter::Status::kOk && follower.set_jinv(online->estimate())) {
        in_use = online->estimate();
        ++out.online_updates;
      } else {
        ++out.online_rejected;
      }
    }
    if (fired && reid && static_cast<int>(out.reidentifications.size()) < reid->max) {
      if (Outcome o = reidentify(); !o.ok()) {
        shape_results();
        return end(o, stopped_text(o));
      }
    }
  }
  shape_results();
  return end({}, "");
}

}  // namespace ijpf::scenarios
