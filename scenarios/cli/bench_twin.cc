// `ijpf bench twin`: the twin at a grasp, per object: the grasp, the twin's own Jacobian and
// inverse Jacobian by central differences (+-0.01 and +-0.02 rad), and the physics rate over
// random exploratory moves (simulated seconds per wall second, one core).
#include <chrono>
#include <cmath>
#include <cstdio>
#include <iostream>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "commands.h"
#include "ijpf/filter/io.h"
#include "ijpf/filter/rng.h"
#include "ijpf/sim/grasp.h"
#include "ijpf/sim/palm_path.h"
#include "ijpf/sim/twin_jacobian.h"

namespace ijpf::cli {
namespace {

struct TwinOptions {
  std::string hand = "urdf/model_o.urdf";
  std::vector<std::string> objects = {"yellow_cylinder", "blue_oval",  "red_hexagon", "white_cuboid",
                                      "blue_prism",      "yellow_pear", "brush",       "green_cube"};
  std::string mounting = "palm-up";
  int moves = 500;
  uint64_t seed = 1;
  sim::GraspSettings grasp;
  sim::WorldSettings world;  // the physics settings (time step, solver); gravity from the mounting
  std::string out;
};

nlohmann::json matrix(const Eigen::MatrixXd& m, double scale) {
  nlohmann::json rows = nlohmann::json::array();
  for (int i = 0; i < m.rows(); ++i) {
    nlohmann::json row = nlohmann::json::array();
    for (int j = 0; j < m.cols(); ++j) row.push_back(std::round(m(i, j) * scale * 1e4) / 1e4);
    rows.push_back(row);
  }
  return rows;
}

int bench_twin(const TwinOptions& o) {
  const sim::HandModel model = sim::load_hand_model(o.hand);
  sim::WorldSettings ws = o.world;
  ws.gravity_P = Eigen::Vector3d(0, 0, o.mounting == "palm-up" ? -9.81 : 9.81);
  nlohmann::json all = nlohmann::json::array();
  for (const std::string& name : o.objects) {
    const std::string dir = o.hand.substr(0, o.hand.find_last_of('/') + 1);
    const sim::ObjectModel object = sim::load_object_model(dir + "objects/" + name + ".urdf");
    sim::HandWorld world(model, ws);
    const auto t0 = std::chrono::steady_clock::now();
    const double s0 = world.time();
    const sim::GraspResult g = sim::establish_grasp(world, object, sim::default_placement(object), o.grasp);
    nlohmann::json r;
    r["object"] = name;
    r["mounting"] = o.mounting;
    r["grasp_ok"] = g.ok;
    if (!g.ok) r["failure"] = g.failure;
    // 0.3 s after each move, as the hold test measures them: with 0.12 s the slower grasps
    // (the brush turned over) had not settled, and their +-0.01 and +-0.02 rad Jacobians came
    // out 28% apart instead of 20%.
    const double settle_s = 0.3;
    const sim::TwinJacobian j1 = sim::measure_twin_jacobian(world, g.servo_goals, 0.01, settle_s);
    const sim::TwinJacobian j2 = sim::measure_twin_jacobian(world, g.servo_goals, 0.02, settle_s);
    r["jacobian_mm_per_rad"] = matrix(j2.J.topRows(3), 1e3);
    r["jacobian_rotation_deg_per_rad"] = matrix(j2.J.bottomRows(3), 180 / M_PI);
    r["inverse_jacobian_rad_per_mm"] = matrix(j2.jinv_position, 1e-3);
    r["condition_02"] = std::round(j2.condition_position * 100) / 100;
    r["condition_01"] = std::round(j1.condition_position * 100) / 100;
    r["smoothness_01_vs_02"] = std::round((j1.J.topRows(3) - j2.J.topRows(3)).norm() /
                                          j2.J.topRows(3).norm() * 1000) / 1000;
    // Random exploratory moves, then back to the grasp.
    const Eigen::Isometry3d start = world.object_pose();
    filter::Rng rng(o.seed);
    int lost = 0;
    for (int k = 0; k < o.moves; ++k) {
      for (int t = 0; t < 3; ++t)
        world.set_servo_goal(t, g.servo_goals[t] + 0.02 * (2 * rng.uniform() - 1));
      world.step(static_cast<int>(std::lround(0.12 / world.time_step())));
      lost += world.object_contacts().size() < 3;
    }
    for (int t = 0; t < 3; ++t) world.set_servo_goal(t, g.servo_goals[t]);
    world.step(static_cast<int>(std::lround(0.62 / world.time_step())));
    const Eigen::Isometry3d end = world.object_pose();
    const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    const double simulated = world.time() - s0;
    r["moves"] = o.moves;
    r["moves_with_lost_contact"] = lost;
    r["return_mm"] = std::round((end.translation() - start.translation()).norm() * 1e6) / 1e3;
    r["return_deg"] = std::round(Eigen::AngleAxisd(start.linear().transpose() * end.linear()).angle() *
                                 180 / M_PI * 1000) / 1000;
    r["sim_time_s"] = std::round(simulated * 10) / 10;
    r["wall_time_s"] = std::round(wall * 100) / 100;
    r["realtime_factor"] = std::round(simulated / wall * 10) / 10;
    std::fprintf(stderr, "%s: grasp %s, condition %.1f, %.1fx real time\n", name.c_str(),
                 g.ok ? "ok" : g.failure.c_str(), j2.condition_position, simulated / wall);
    all.push_back(r);
  }
  if (!o.out.empty()) filter::write_file_atomically(o.out, all.dump(2) + "\n");
  std::cout << all.dump() << std::endl;
  return 0;
}

struct ReachOptions {
  TwinOptions twin;
  int directions = 8;
  double length_mm = 15;
  double square_mm = 15;
  double spacing_mm = 0.5;
  // The square's search (sim::search_square): each squeeze tension, from each first corner,
  // each way round, until a try completes. The lines use the first squeeze tension.
  std::vector<double> squeeze_n = sim::SquareSearch().squeeze_tensions;
  std::vector<int> first_corners = sim::SquareSearch().first_corners;
  bool one_way = false;
  std::vector<Eigen::Vector2d> centres = sim::SquareSearch().centres;  // m, from the grasp's POM
};

// "X,Y" in mm, a square's centre from the grasp's POM.
Eigen::Vector2d parse_centre_mm(const std::string& text) {
  double x = 0, y = 0;
  char tail = 0;
  if (std::sscanf(text.c_str(), "%lf,%lf%c", &x, &y, &tail) != 2 || !std::isfinite(x) || !std::isfinite(y) ||
      std::abs(x) > 50 || std::abs(y) > 50)
    throw CLI::ValidationError("--square-centre", "'" + text + "' is not X,Y in mm (each within +-50)");
  return Eigen::Vector2d(x, y) * 1e-3;
}

// How far each grasp carries the POM parallel to the palm: straight out from the grasp in each
// direction, and round a square (issue 3's 15 x 15 mm check; centred on the grasp, then off it,
// as --square-centre lists). Each path starts from a fresh grasp.
int bench_reach(const ReachOptions& o) {
  const sim::HandModel model = sim::load_hand_model(o.twin.hand);
  sim::WorldSettings ws = o.twin.world;
  ws.gravity_P = Eigen::Vector3d(0, 0, o.twin.mounting == "palm-up" ? -9.81 : 9.81);
  sim::PalmPathSettings ps;
  ps.squeeze_tension = o.squeeze_n.front();
  nlohmann::json all = nlohmann::json::array();
  const std::string dir = o.twin.hand.substr(0, o.twin.hand.find_last_of('/') + 1);
  for (const std::string& name : o.twin.objects) {
    const sim::ObjectModel object = sim::load_object_model(dir + "objects/" + name + ".urdf");
    auto run_path = [&](const std::vector<Eigen::Vector2d>& path, const sim::PalmPathSettings& settings) {  // a fresh grasp
      sim::HandWorld world(model, ws);
      const sim::GraspResult g = sim::establish_grasp(world, object, sim::default_placement(object), o.twin.grasp);
      if (!g.ok) throw std::runtime_error(name + ": no grasp: " + g.failure);
      std::vector<double> goals = g.servo_goals;
      return sim::follow_palm_path(world, &goals, path, settings);
    };
    nlohmann::json r{{"object", name}, {"mounting", o.twin.mounting}};
    nlohmann::json reach = nlohmann::json::array();
    std::string line;
    for (int d = 0; d < o.directions; ++d) {
      const double a = 2 * M_PI * d / o.directions;
      const sim::PalmPathResult res = run_path(sim::palm_line(a, o.length_mm * 1e-3, o.spacing_mm * 1e-3), ps);
      const double got = res.pom.empty() ? 0.0 : res.pom.back().head<2>().dot(Eigen::Vector2d(std::cos(a), std::sin(a)));
      reach.push_back({{"deg", std::round(a * 180 / M_PI * 10) / 10},
                       {"reach_mm", std::round(got * 1e5) / 100},
                       {"completed", res.completed},
                       {"min_tension_n", std::round(res.min_tension * 10) / 10},
                       {"stopped", res.stopped}});
      char b[48];
      std::snprintf(b, sizeof b, " %.0f deg %.1f%s", a * 180 / M_PI, 1e3 * got, res.completed ? "+" : "");
      line += b;
    }
    r["reach"] = reach;
    if (o.square_mm > 0) {
      sim::SquareSearch search;
      search.side = o.square_mm * 1e-3;
      search.spacing = o.spacing_mm * 1e-3;
      search.squeeze_tensions = o.squeeze_n;
      search.first_corners = o.first_corners;
      search.both_ways = !o.one_way;
      search.centres = o.centres;
      int n = 0;
      const sim::SquareCrossing sc = sim::search_square(
          model, object, ws, o.twin.grasp, ps, search, [&](const sim::SquareTry& t) {
            std::fprintf(stderr,
                         "%s: square try %d (centre %+.1f, %+.1f mm, squeeze %g N, from corner %d%s): %d/%d waypoints\n",
                         name.c_str(), ++n, 1e3 * t.centre.x(), 1e3 * t.centre.y(), t.squeeze_tension, t.first_corner,
                         t.clockwise ? ", clockwise" : "", t.result.waypoints_reached, t.waypoints);
          });
      const sim::SquareTry& t = sc.best;
      r["square"] = {{"side_mm", o.square_mm},
                     {"waypoints", t.waypoints},
                     {"reached", t.result.waypoints_reached},
                     {"completed", t.result.completed},
                     {"worst_error_mm", std::round(t.result.worst_error * 1e5) / 100},
                     {"centre_mm", {std::round(t.centre.x() * 1e5) / 100, std::round(t.centre.y() * 1e5) / 100}},
                     {"squeeze_n", t.squeeze_tension},
                     {"first_corner", t.first_corner},
                     {"clockwise", t.clockwise},
                     {"tries", sc.tries},
                     {"stopped", t.result.stopped}};
      line += " | square " + std::to_string(t.result.waypoints_reached) + "/" + std::to_string(t.waypoints) + " (" +
              std::to_string(sc.tries) + (sc.tries == 1 ? " try)" : " tries)");
    }
    std::fprintf(stderr, "%s (%s): reach (mm)%s\n", name.c_str(), o.twin.mounting.c_str(), line.c_str());
    all.push_back(r);
  }
  if (!o.twin.out.empty()) filter::write_file_atomically(o.twin.out, all.dump(2) + "\n");
  std::cout << all.dump() << std::endl;
  return 0;
}

}  // namespace

void add_bench_twin(CLI::App& bench, Run* run) {
  CLI::App* t = bench.add_subcommand(
      "twin", "Grasp each object on the twin: its Jacobian, inverse Jacobian and physics rate");
  auto o = std::make_shared<TwinOptions>();
  t->add_option("--hand", o->hand, "Hand description")->check(CLI::ExistingFile)->capture_default_str();
  t->add_option("--objects", o->objects, "Objects (names in urdf/objects/)")->capture_default_str();
  t->add_option("--mounting", o->mounting, "palm-up (gravity toward the palm) or turned-over")
      ->check(CLI::IsMember({"palm-up", "turned-over"}))->capture_default_str();
  t->add_option("--moves", o->moves, "Random +-0.02 rad moves")->check(CLI::Range(0, 1000000))
      ->capture_default_str();
  add_seed_option(t, &o->seed, "Seed of the moves");
  t->add_option("--holding-tension", o->grasp.holding_tension, "N per tendon that closing stops at")
      ->check(CLI::Range(1.0, 300.0))->capture_default_str();
  // The physics settings, to measure what another setting costs or buys (BENCHMARKS.md).
  t->add_option("--time-step", o->world.time_step, "s per physics step")->check(CLI::Range(1e-5, 1e-2))->capture_default_str();
  t->add_option("--solver-iterations", o->world.solver_iterations, "Solver iterations per step")
      ->check(CLI::Range(1, 1000))->capture_default_str();
  t->add_option("--solver", o->world.solver,
                "Contact solver: si (sequential impulses, the twin's), bullet-si (Bullet's stock solver, "
                "whose cone projection takes atan2), si-atan2 (the twin's with Bullet's projection: "
                "bullet-si bit for bit) or mlcp (Bullet's MLCP, Dantzig); all but si for comparison")
      ->check(CLI::IsMember({"si", "si-atan2", "bullet-si", "mlcp"}));
  t->add_flag("--warm-start,!--no-warm-start", o->world.articulated_warmstarting,
              "Start each step's contact impulses from the last step's (the twin's default), or not")
      ->capture_default_str();
  t->add_option("--residual-threshold", o->world.residual_threshold,
                "Stop a step's solver iterations once their squared velocity change is below this, (m/s)^2 (0: every iteration)")
      ->check(CLI::Range(0.0, 1.0))->capture_default_str();
  t->add_option("--out", o->out, "Also write the JSON here");
  t->callback([run, o] { *run = [o] { return bench_twin(*o); }; });

  CLI::App* r = bench.add_subcommand(
      "reach", "How far each grasp carries the POM parallel to the palm (lines out from the grasp, a square)");
  auto q = std::make_shared<ReachOptions>();
  r->add_option("--hand", q->twin.hand, "Hand description")->check(CLI::ExistingFile)->capture_default_str();
  r->add_option("--objects", q->twin.objects, "Objects (names in urdf/objects/)")->capture_default_str();
  r->add_option("--mounting", q->twin.mounting, "palm-up (gravity toward the palm) or turned-over")
      ->check(CLI::IsMember({"palm-up", "turned-over"}))->capture_default_str();
  r->add_option("--directions", q->directions, "Lines out from the grasp, evenly spread")->check(CLI::Range(0, 64))->capture_default_str();
  r->add_option("--length", q->length_mm, "mm of each line")->check(CLI::Range(0.5, 50.0))->capture_default_str();
  r->add_option("--square", q->square_mm, "mm side of the square round the grasp (0: none)")->check(CLI::Range(0.0, 50.0))->capture_default_str();
  r->add_option("--spacing", q->spacing_mm, "mm between waypoints")->check(CLI::Range(0.05, 5.0))->capture_default_str();
  r->add_option("--holding-tension", q->twin.grasp.holding_tension, "N per tendon that closing stops at")
      ->check(CLI::Range(1.0, 300.0))->capture_default_str();
  r->add_option("--squeeze", q->squeeze_n, "N: the slackest tendon is held near this (several: the square tries each)")
      ->check(CLI::Range(0.0, 100.0))->capture_default_str();
  r->add_option("--first-corner", q->first_corners,
                "Corners the square goes round from (0 -x -y, 1 +x -y, 2 +x +y, 3 -x +y; several: each is tried)")
      ->check(CLI::Range(0, 3))->capture_default_str();
  r->add_flag("--one-way", q->one_way, "Try the square counter-clockwise only");
  std::string centres_default;
  for (const Eigen::Vector2d& c : sim::SquareSearch().centres) {
    char b[40];
    std::snprintf(b, sizeof b, "%s%g,%g", centres_default.empty() ? "" : " ", 1e3 * c.x(), 1e3 * c.y());
    centres_default += b;
  }
  r->add_option_function<std::vector<std::string>>(
       "--square-centre",
       [q](const std::vector<std::string>& v) {
         q->centres.clear();
         for (const std::string& t : v) q->centres.push_back(parse_centre_mm(t));
       },
       "X,Y mm: where the square is centred from the grasp's POM (several: each is tried, in order)")
      ->default_str(centres_default);
  r->add_option("--out", q->twin.out, "Also write the JSON here");
  r->callback([run, q] { *run = [q] { return bench_reach(*q); }; });
}

}  // namespace ijpf::cli
