// Carrying the grasped object's POM along a path parallel to the palm with the twin's own
// Jacobian: the "some actuator sequence" of issue 3's workspace check, and the tool that maps
// how far the twin's grasps reach. The twin's ground truth closes the loop (no camera, no
// estimator): this measures the hand, not the method.
//
// Each waypoint is an x-y offset (palm frame) from where the POM started. Corrections use the
// pseudoinverse of the x-y rows of a finite-difference Jacobian (re-measured every few
// waypoints); the remaining actuator direction, which moves the object along the palm normal and
// changes the squeeze, keeps the slackest tendon near a set tension, so no finger lets go.
#pragma once

#include <Eigen/Core>
#include <functional>
#include <string>
#include <vector>

#include "ijpf/sim/grasp.h"
#include "ijpf/sim/hand_world.h"

namespace ijpf::sim {

struct PalmPathSettings {
  double max_step = 0.01;        // rad: largest actuator change per correction
  int corrections = 6;           // per waypoint, at most
  double tolerance = 0.0002;     // m: a waypoint is reached this close (x-y)
  double settle_s = 0.06;        // simulated s after each correction
  int jacobian_every = 6;        // waypoints between Jacobian measurements
  double jacobian_step = 0.01;   // rad
  double squeeze_tension = 30;   // N: the slackest tendon is held near this
  double squeeze_gain = 0.0005;  // rad per N of shortfall, along the remaining direction
  double lost_error = 0.003;     // m: the POM this far (x-y) from its waypoint: the grasp failed
};

struct PalmPathResult {
  int waypoints_reached = 0;          // in order, before the grasp failed (all: completed)
  bool completed = false;
  double worst_error = 0;             // m, x-y distance from each waypoint after its corrections
  double min_tension = 0;             // N, the slackest tendon seen
  std::string stopped;                // why it stopped early ("" when completed)
  std::vector<Eigen::Vector3d> pom;   // POM offset (palm frame, m) after each reached waypoint
};

// `goals` are the servo goals at the start (the grasp's) and are updated as the path goes.
PalmPathResult follow_palm_path(HandWorld& world, std::vector<double>* goals, const std::vector<Eigen::Vector2d>& waypoints,
                                const PalmPathSettings& settings = {});

// A straight line from the start in direction `angle` (rad, from the palm's x axis) out to
// `length`, and a square of side `side` centred at `centre`, both at `spacing`. The square's
// path: from the start to the centre, out to a corner, once round, back to the centre. The
// corners are numbered counter-clockwise from -x -y (0: -x -y, 1: +x -y, 2: +x +y, 3: -x +y);
// `first_corner` is where it goes round from, counter-clockwise unless `clockwise`.
std::vector<Eigen::Vector2d> palm_line(double angle, double length, double spacing);
std::vector<Eigen::Vector2d> palm_square(const Eigen::Vector2d& centre, double side, double spacing,
                                         int first_corner = 0, bool clockwise = false);

// A search for an actuator sequence that carries the POM round a square: from a fresh grasp each
// try, follow_palm_path round palm_square at each centre, with each squeeze tension, from each
// first corner, each way round (in that order of nesting) until a try completes.
// Which squeeze and which way round keep a grasp whole is not smooth in the settings: near the
// edge of the workspace a try that tips the object out and one that completes differ by 5 N of
// squeeze (twin sweep 2026-12-14), so the search tries them in a fixed order.
struct SquareSearch {
  double side = 0.015;      // m
  double spacing = 0.0005;  // m between waypoints
  std::vector<double> squeeze_tensions = {35, 45};  // N
  std::vector<int> first_corners = {0, 1, 2, 3};
  bool both_ways = true;
  // Where the square is centred, relative to the grasp's POM (m, palm frame), tried in this
  // order, outermost: the grasp first. Empty is an error. The pear reaches 7.2 to 8.8 mm from its
  // grasp toward +x +y and 16 to 20 mm toward -x and -y (`ijpf bench reach --directions 16`), so
  // a square centred on its grasp puts one corner (10.6 mm out) past the edge of its workspace,
  // and whether a try gets round it turns on the last bits of the arithmetic: on the twin with
  // gravity scaled by 1 to 1 + 1e-11, 2 of 6 such searches completed (BENCHMARKS.md, "How far
  // the grasps carry the POM"). Moved 2 or 3 mm toward -x -y the square lies inside it: with
  // these centres the search completed for all eight objects at the old and the shipped solver
  // settings, each with gravity scaled by 1, 1 +- 1e-13 and 1 + 1e-12 or 1 - 1e-12 (8 searches).
  std::vector<Eigen::Vector2d> centres = {Eigen::Vector2d::Zero(), Eigen::Vector2d(-0.002, -0.002),
                                          Eigen::Vector2d(-0.003, -0.003)};
};

struct SquareTry {
  Eigen::Vector2d centre = Eigen::Vector2d::Zero();
  double squeeze_tension = 0;
  int first_corner = 0;
  bool clockwise = false;
  int waypoints = 0;  // on the path
  PalmPathResult result;
};

// The try that completed (the last one), or else the one that got furthest; `tries` counts
// them. `progress` hears of each try as it ends.
struct SquareCrossing {
  SquareTry best;
  int tries = 0;
};
SquareCrossing search_square(const HandModel& model, const ObjectModel& object, const WorldSettings& world,
                             const GraspSettings& grasp, const PalmPathSettings& path, const SquareSearch& search,
                             const std::function<void(const SquareTry&)>& progress = {});

}  // namespace ijpf::sim
