// `ijpf bench camera`: the in-palm camera's cost per frame on the twin, render (OSMesa, llvmpipe)
// and track (AprilTag + pose) timed apart, over random exploratory moves of a grasped object
// (physics between frames, not timed). For one core: LP_NUM_THREADS=1 taskset -c 0 ijpf bench camera.
#include <algorithm>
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
#include "ijpf/hal/tracker.h"
#include "ijpf/sim/grasp.h"
#include "ijpf/sim/renderer.h"

namespace ijpf::cli {
namespace {

struct CameraOptions {
  std::string hand = "urdf/model_o.urdf";
  std::string object = "yellow_cylinder";
  int frames = 300;
  double pixel_noise = 2.0;
  int supersampling = 2;
  uint64_t seed = 1;
  bool full_frame = false;  // search every frame whole (the tracker's search_near_last off)
  bool whole_frames = false;  // render every frame whole, not the tracker's window only
  double search_margin = hal::TrackerSettings{}.search_margin;  // tag widths
  std::string out;
};

int bench_camera(const CameraOptions& o) {
  const sim::HandModel model = sim::load_hand_model(o.hand);
  const std::string dir = o.hand.substr(0, o.hand.find_last_of('/') + 1);
  const sim::ObjectModel object = sim::load_object_model(dir + "objects/" + o.object + ".urdf");
  sim::HandWorld world(model, sim::WorldSettings{});
  const sim::GraspResult g = sim::establish_grasp(world, object, sim::default_placement(object));
  if (!g.ok) {
    std::cerr << "ijpf bench camera: " << o.object << ": " << g.failure << "\n";
    return 1;
  }
  const hal::CameraIntrinsics cam;
  hal::TrackerSettings ts;
  ts.tag_id = object.tag_id;
  ts.tag_size = object.tag_size;
  ts.X_TP = object.X_TP;
  ts.search_near_last = !o.full_frame;
  ts.search_margin = o.search_margin;
  const hal::TagTracker tracker(cam, ts);
  sim::Renderer renderer(o.seed, o.supersampling);
  sim::ImageEffects fx;
  fx.pixel_noise = o.pixel_noise;
  const Eigen::Isometry3d X_PC = sim::palm_camera_pose(world);
  filter::Rng rng(o.seed);
  std::vector<double> render_ms, track_ms, error_mm;
  int found = 0, windowed = 0, rereads = 0;
  using clock = std::chrono::steady_clock;
  for (int k = 0; k < o.frames; ++k) {
    for (int t = 0; t < 3; ++t)
      world.set_servo_goal(t, g.servo_goals[t] + 0.02 * (2 * rng.uniform() - 1));
    world.step(33);
    // As a run's loop reads the twin (scenarios::HandLoop): the tracker's window only, and the
    // whole frame again where the tag is not in it.
    const std::vector<sim::Drawable> scene = sim::twin_scene(world, false);
    const cv::Rect window = o.whole_frames ? cv::Rect() : tracker.search_region();
    using ms = std::chrono::duration<double, std::milli>;
    auto t0 = clock::now();
    cv::Mat img = window.empty() ? renderer.render(scene, X_PC, cam, fx) : renderer.render(scene, X_PC, cam, fx, window);
    auto t1 = clock::now();
    hal::TrackResult tr = window.empty() ? tracker.track(img) : tracker.track_window(img, window);
    auto t2 = clock::now();
    double render = ms(t1 - t0).count(), track = ms(t2 - t1).count();
    if (!window.empty()) ++windowed;
    if (!window.empty() && !tr.has_corners) {
      ++rereads;
      t0 = clock::now();
      img = renderer.render(scene, X_PC, cam, fx);
      t1 = clock::now();
      tr = tracker.track(img);
      t2 = clock::now();
      render += ms(t1 - t0).count();
      track += ms(t2 - t1).count();
    }
    if (tr.ok()) {
      ++found;
      const Eigen::Vector3d truth = (X_PC.inverse() * world.pom_pose()).translation();
      error_mm.push_back(1e3 * (tr.X_CP.translation() - truth).norm());
    }
    render_ms.push_back(render);
    track_ms.push_back(track);
    if ((k + 1) % 100 == 0 || k + 1 == o.frames)
      std::fprintf(stderr, "\rijpf bench camera: %d/%d frames", k + 1, o.frames), std::fflush(stderr);
  }
  std::fprintf(stderr, "\n");
  auto quantile = [](std::vector<double> v, double q) {
    if (v.empty()) return std::nan("");
    std::sort(v.begin(), v.end());
    return v[std::min(v.size() - 1, static_cast<std::size_t>(q * v.size()))];
  };
  auto median = [&](const std::vector<double>& v) { return quantile(v, 0.5); };
  auto mean = [](const std::vector<double>& v) {
    double s = 0;
    for (double x : v) s += x;
    return s / v.size();
  };
  const double r = mean(render_ms), t = mean(track_ms);
  nlohmann::json j;
  j["object"] = o.object;
  j["width"] = cam.width;
  j["height"] = cam.height;
  j["supersampling"] = o.supersampling;
  j["pixel_noise"] = o.pixel_noise;
  j["frames"] = o.frames;
  j["tag_found"] = found;
  j["search"] = o.full_frame ? "full frame" : "near the last find";
  j["search_margin"] = o.search_margin;
  j["frames_windowed"] = windowed;  // rendered as the tracker's window only
  j["frames_reread_whole"] = rereads;  // the tag not in the window: rendered again whole
  // The POM's tracked position against the twin's, over the frames the tag was found in.
  j["pom_error_mm_median"] = std::round(median(error_mm) * 1e4) / 1e4;
  j["pom_error_mm_p95"] = std::round(quantile(error_mm, 0.95) * 1e4) / 1e4;
  j["render_ms_mean"] = std::round(r * 1000) / 1000;
  j["render_ms_median"] = std::round(median(render_ms) * 1000) / 1000;
  j["track_ms_mean"] = std::round(t * 1000) / 1000;
  j["track_ms_median"] = std::round(median(track_ms) * 1000) / 1000;
  j["fps"] = std::round(1000.0 / (r + t) * 10) / 10;
  if (!o.out.empty()) filter::write_file_atomically(o.out, j.dump(2) + "\n");
  std::cout << j.dump() << std::endl;
  return 0;
}

}  // namespace

void add_bench_camera(CLI::App& bench, Run* run) {
  CLI::App* c = bench.add_subcommand(
      "camera", "Render and track the in-palm camera on the twin: milliseconds per frame");
  auto o = std::make_shared<CameraOptions>();
  c->add_option("--hand", o->hand, "Hand description")->check(CLI::ExistingFile)->capture_default_str();
  c->add_option("--object", o->object, "Object (name in urdf/objects/)")->capture_default_str();
  c->add_option("--frames", o->frames, "Frames")->check(CLI::Range(1, 1000000))->capture_default_str();
  c->add_option("--pixel-noise", o->pixel_noise, "Pixel noise std, grey levels")
      ->check(CLI::Range(0.0, 100.0))->capture_default_str();
  c->add_option("--supersampling", o->supersampling, "Supersampling factor")
      ->check(CLI::Range(1, 4))->capture_default_str();
  add_seed_option(c, &o->seed, "Seed of the moves and the noise");
  c->add_flag("--full-frame", o->full_frame, "Search every frame whole, not first around where the tag was last found");
  c->add_flag("--whole-frames", o->whole_frames,
              "Render every frame whole, not only the window the tracker searches (as a run with a video)");
  c->add_option("--search-margin", o->search_margin, "The tracker's search region around its last find, tag widths on every side")
      ->check(CLI::Range(0.0, 10.0))->capture_default_str();
  c->add_option("--out", o->out, "Also write the JSON here");
  c->callback([run, o] { *run = [o] { return bench_camera(*o); }; });
}

}  // namespace ijpf::cli
