// The experiment loop's stages as a library: self-identification (Algorithm 1 through the HAL:
// exploratory moves held until the object settles, then held-out moves) and path following
// (Algorithm 2). Both see only a hal::Hand and a hal::PomTracker, so they run unchanged on the
// twin, on the Dynamixel backend and on a scripted hand in the tests. Whatever is written or
// shown (path.csv, videos, plots, metrics.json, progress) is an Observer's business.
#pragma once

#include <Eigen/Core>
#include <limits>
#include <optional>
#include <string>
#include <vector>

#include "ijpf/control/follower.h"
#include "ijpf/control/path.h"
#include "ijpf/filter/estimator.h"
#include "ijpf/filter/online.h"
#include "ijpf/filter/prior.h"
#include "ijpf/filter/rng.h"
#include "ijpf/hal/hand.h"
#include "ijpf/hal/profile.h"
#include "ijpf/hal/tracker.h"

namespace ijpf::scenarios {

// How a stage ended. Anything but kOk comes with a one-line message for a person.
enum class StageStatus {
  kOk,
  kTagLost,    // the tag was not seen when it had to be (too many moves, too many steps)
  kSlipped,    // the POM left the goal path by more than the abort distance
  kHandError,  // the backend failed to read or write (a servo, the camera)
  kStopped,    // SIGINT or SIGTERM asked the loop to stop
  kNotConverged,  // identification ended unconverged and the path needs a converged estimate
};
const char* to_string(StageStatus s);

struct Outcome {
  StageStatus status = StageStatus::kOk;
  std::string message;
  bool ok() const { return status == StageStatus::kOk; }
};
// What metrics.json's `stopped` says of an outcome: the signal's name for a stop request
// ("SIGINT"), else the message; "" for kOk.
std::string stopped_text(const Outcome& o);

// One sample of the loop: the hand's reading, its camera frame and what the tracker saw.
struct Sample {
  hal::HandReading reading;
  hal::CameraFrame frame;
  hal::TrackResult track;
  std::optional<Eigen::Vector3d> pom;  // m, camera frame; empty when the tag was not tracked
  // Windowed reads (HandLoop::set_windowed_reads): the camera read the tracker's window only;
  // and the tag was not in it, so the whole image was read again (`frame` is that one).
  bool windowed = false, window_missed = false;
};

// One exploratory move of identification, as the observers see it.
struct ExploreRecord {
  int index = 0;             // 1-based over every move made, held-out ones included
  int reidentification = 0;  // 0: identification; k: the path's k-th re-identification
  bool held_out = false;     // kept back from the estimator to measure it
  Eigen::VectorXd goals;     // servo rad: where the actuators were sent
  std::optional<filter::Move> move;  // empty when the tag was lost before or after the move
  filter::StepReport report; // the estimator's update (moves it was given)
};

struct Identification {
  Outcome outcome;
  int reidentification = 0;  // 0: identification before the path; k: the path's k-th re-identification
  std::string estimator;     // the estimator's name
  Eigen::MatrixXd jinv;      // actuator rad per POM m: the estimate Algorithm 2 uses
  Eigen::MatrixXd spread;    // element-wise std of the belief
  int iterations = 0;        // moves the estimator used
  int rejected_moves = 0;    // moves it could not use (its status: degenerate weights, bad input)
  bool converged = false;
  std::vector<filter::Move> used, held;
  double held_out_error = std::numeric_limits<double>::quiet_NaN();  // relative; NaN: none held
  double filter_seconds = 0; // wall time inside the estimator's updates
  int lost_moves = 0;        // moves drawn again because the tag was lost
  Eigen::VectorXd home;      // servo rad: the actuators' positions where identification began
};

// The goal path, absolute, as the follow stage drives it.
struct PathPlan {
  control::Path waypoints;   // the shape's waypoints (m, camera frame), resampled
  std::vector<int> defining; // indices into waypoints of the shape's defining points
  control::Path followed;    // the approach, then the waypoints
  int approach = 0;          // waypoints of `followed` before the shape's first
};

// One control step of the follow stage. The pointers are valid during the on_step call only:
// an observer that keeps what it saw copies it.
struct StepRecord {
  int step = 0;
  const Sample* sample = nullptr;          // what the follower saw (the POM before the step)
  const control::FollowStep* follow = nullptr;
  const Eigen::VectorXd* goals = nullptr;  // servo rad: the goals that brought the hand there
  bool on_shape = false;                   // the goal is one of the shape's, not the approach's
  bool applied = false;                    // the step's actuator change is sent to the hand (zero while waiting)
  // The re-identification trigger's window: the relative prediction error of the J^+ in use over
  // the last informative steps (NaN until the window is full), and re-identifications so far.
  double prediction_error = std::numeric_limits<double>::quiet_NaN();
  int reidentifications = 0;
};

// One re-identification along the path (issue 19): where the trigger fired and what came of it.
struct Reidentified {
  int step = 0;                 // the control step after which it fired
  int waypoint = 0;             // the followed path's waypoint being driven to (shape index; negative: approach)
  double prediction_error = 0;  // the trigger window's error when it fired
  int moves = 0;                // exploratory moves given to the estimator
  bool converged = false;       // false: the J^+ in use was kept (as it is when not adopted)
  bool tag_lost = false;        // it gave up with the tag lost on too many moves (the J^+ in use was kept)
  // The trigger's measure over the window's steps (the last `window` before it fired) for the J^+
  // in use and for the re-identified one (NaN when it did not converge).
  double error_in_use = 0, error_new = 0;
  bool adopted = false;         // the re-identified J^+ steers from here on
  double jinv_change = 0;       // ||J^+ new - J^+ in use|| / ||J^+ in use|| (0 when not converged)
};

struct FollowResult {
  Outcome outcome;
  // The online estimator, where one was given: its name and the control steps it was given,
  // left out as too short (or with the tag lost), and could not use.
  std::string online;
  int online_updates = 0, online_skipped = 0, online_rejected = 0;
  bool reidentify = false;  // the trigger could re-identify (else it only measured)
  std::vector<Reidentified> reidentifications;
  std::string stopped;  // why the path was cut short; empty when it was not
  // The shape's waypoints, in order, as the follower left them (index: into PathPlan::waypoints).
  std::vector<control::WaypointResult> results;
  int steps = 0;
};

// Everything a stage tells: override what is of interest. Called on the loop's thread, in order
// of add_observer; what the arguments point to lives for the call only.
class Observer {
 public:
  virtual ~Observer() = default;
  virtual void on_sample(const Sample&) {}               // every sample the loop takes
  virtual void on_explore(const ExploreRecord&) {}       // each exploratory move
  virtual void on_identified(const Identification&) {}  // also after each re-identification (see its field)
  virtual void on_reidentified(const Reidentified&) {}  // its outcome, after on_identified
  virtual void on_path_start(const PathPlan&) {}
  virtual void on_step(const StepRecord&) {}             // each control step, before it is applied
  virtual void on_path_end(const FollowResult&) {}
};

// The hand, the tracker and the observers: what both stages drive.
class HandLoop {
 public:
  HandLoop(hal::Hand& hand, const hal::PomTracker& tracker) : hand_(hand), tracker_(tracker) {}
  void add_observer(Observer* observer) { observers_.push_back(observer); }
  // Windowed reads: each sense() asks the hand for the tracker's search region only
  // (Hand::request_region), and where the tag is not in the window it reads the whole image
  // again (on the twin: the same instant, rendered whole) and tracks that: the same POM as whole
  // frames give, at the cost of the pixels the tracker looks at. Off by default: observers that
  // show or record the image (a video, a ROS image topic) need whole frames.
  void set_windowed_reads(bool on) { windowed_ = on; }

  // Reads the hand and its camera and tracks the POM; tells the observers. A read failure or a
  // stop request comes back as the outcome (and nothing is sampled).
  Outcome sense();
  Outcome write(const Eigen::VectorXd& goals);
  const Sample& now() const { return now_; }
  hal::Hand& hand() { return hand_; }

  template <typename F>
  void notify(F&& f) {
    const hal::profile::Scope timed(hal::profile::Part::kRecorders);
    for (Observer* o : observers_) f(*o);
  }

 private:
  hal::Hand& hand_;
  const hal::PomTracker& tracker_;
  std::vector<Observer*> observers_;
  Sample now_, next_;
  bool windowed_ = false;
};

struct IdentifySettings {
  double explore_rad = 0.03;    // each actuator's goal uniform in +-this of where it began
  double min_move_ratio = 1.4;  // a move shorter than this * explore_rad is drawn again
  int settle_periods = 2;       // control periods each goal is held after the move
  int max_iterations = 30;      // moves given to the estimator at most (used or not)
  int held_out = 3;             // further moves kept back to measure the estimate
  int max_lost_moves = 20;      // moves with the tag lost before identification gives up
};

// Algorithm 1 through the HAL, from wherever the hand is: each move sends every actuator to a
// random goal within +-explore_rad of the start (drawn from `rng`), holds it settle_periods,
// samples the POM and gives the move the encoders saw and the POM change to the estimator, until
// it converges or max_iterations moves were given (a move the estimator cannot use counts too);
// then held_out more moves. Takes the first sample itself. The observers hear on_identified
// however it ended (see the outcome).
// `reidentification` is passed to the observers in the records (0: the identification before
// the path).
Identification identify(HandLoop& loop, filter::Estimator& estimator, filter::Rng& rng,
                        const IdentifySettings& settings, int reidentification = 0);

struct FollowSettings {
  control::FollowerSettings follower;
  double spacing = 0.5e-3;       // m, between the approach's waypoints
  bool centre = true;            // the shape's bounding box centred on the start (else its first point)
  double range = 0.6;            // rad: goals stay within +-this of `home`
  double abort_distance = 5e-3;  // m from the followed path: the object slipped
  // Online learning (issue 19): a control step whose POM change is shorter than this is not
  // given to the online estimator (mostly tracker noise).
  double online_min_move = 2e-5;  // m
  // The prediction-error window over the same steps: measured on every path, for path.csv; it
  // re-identifies only where follow() is given a Reidentify.
  filter::TriggerSettings trigger;
};

// Re-identification along the path (issue 19): when the trigger fires, the follower holds,
// Algorithm 1 runs again around where the actuators are, from the current belief (its mean: the
// J^+ in use; its spread: the prior's, since a changed grasp's J^+ may lie wherever a grasp's
// may), with the exact posterior (a static KalmanJacobian, the convergence test of `convergence`),
// the actuators go back to where they were, and the path resumes with the new J^+ (if it
// converged) and the online estimator, if any, restarted from it. A re-identification that loses
// the tag on more than max_lost_moves moves (exploring far along a path can take the tag out of
// view) goes back and resumes with the J^+ in use: it does not cost the path. A hand error or a
// stop request during it ends the path as it would any step.
struct Reidentify {
  IdentifySettings identify;           // its exploratory moves (held_out is ignored: none are held)
  filter::ConvergenceSettings convergence;
  double sigma = 0.003;                // servo rad, as equation 8's
  Eigen::MatrixXd prior_std;           // actuators x 3, rad per m
  filter::Rng* rng = nullptr;          // the exploration's draws
  int max = 3;                         // per path; the trigger only measures after that
  int max_lost_moves = 5;              // replaces identify.max_lost_moves
  // Adopt a converged re-identification only if it predicts the window's steps better than the
  // J^+ in use (the trigger's measure); false: adopt every converged one.
  bool only_if_better = true;
};

// A shape to draw: its waypoints relative to the POM's start (m, resampled) and the indices of
// its defining points among them (segment ends, before resampling).
struct Shape {
  control::Path waypoints;
  std::vector<int> defining;
};

// Algorithm 2 along `shape`: the actuators back to `home`, the shape placed at the POM seen
// there (centred on it or begun at it), an approach to its first point when centred, then
// equation 10 each control step until every waypoint is handled, the tag stays lost, the object
// slips, or the hand fails (a read or write, or no actuator loads while the grip guard is on).
// With `online`, every control step whose encoders and POM were both measured before and after
// it is also a move for that estimator (its belief started where identification left it), and
// its estimate is the J^+ of the steps after: an estimator that keeps learning and, if it
// forgets, follows a J^+ that drifts.
// Throws std::invalid_argument only for a bad J^+ or shape (before anything moves).
// The belief an estimator that goes on from an estimate starts with: its mean, and its spread as
// independent stds, floored (an entry the moves pinned down still gets some room to move).
filter::Prior belief_from(const Eigen::MatrixXd& jinv, const Eigen::MatrixXd& spread);

// With `reidentify`, the trigger re-identifies (above).
FollowResult follow(HandLoop& loop, const Eigen::MatrixXd& jinv, const Shape& shape,
                    const Eigen::VectorXd& home, const FollowSettings& settings,
                    filter::Estimator* online = nullptr, const Reidentify* reidentify = nullptr);

}  // namespace ijpf::scenarios
