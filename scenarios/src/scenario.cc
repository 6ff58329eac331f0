#include "ijpf/scenarios/scenario.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <sstream>

#include "ijpf/filter/io.h"
#include "yaml_reader.h"

namespace ijpf::scenarios {

Scenario load_scenario(const std::string& path, const std::vector<std::string>& sets) {
  Scenario s;
  s.source = path;
  YAML::Node root = load_yaml(path, "scenario file");
  if (!root.IsMap()) throw ScenarioError(path + ": a scenario is a map of keys");
  for (const auto& set : sets) {
    apply_set(root, set, path);
    s.set_on_command_line.insert(set.substr(0, set.find('=')));
  }
  const Reader r{path};
  bool have_object = false, have_path = false;
  section(r, root, "", {
      {"name", [&](auto& n, auto& k) { s.name = r.text(n, k); }},
      {"hand", [&](auto& n, auto& k) { s.hand = r.text(n, k); }},
      {"object", [&](auto& n, auto& k) { s.object = r.text(n, k); have_object = true; }},
      {"prior", [&](auto& n, auto& k) { s.prior = r.text(n, k); }},
      {"seed", [&](auto& n, auto& k) { s.seed = r.uint64(n, k); }},
      {"pom", [&](auto& n, auto& k) {
         section(r, n, k, {{"tag_id", [&](auto& m, auto& q) { s.tag_id = r.integer(m, q, 0, 586); }},
                           {"tag_size_mm", [&](auto& m, auto& q) { s.tag_size_mm = r.number(m, q, 1, 200); }}});
       }},
      {"events", [&](auto& n, auto& k) {
         if (!n.IsSequence()) r.fail(k, "expected a list of events; got " + describe(n));
         for (std::size_t i = 0; i < n.size(); ++i) {
           GraspEvent e;
           const std::string key = k + "[" + std::to_string(i) + "]";
           auto vec3 = [&](const YAML::Node& m, const std::string& q, double limit) {
             if (!m.IsSequence() || m.size() != 3) r.fail(q, "expected [x, y, z]; got " + describe(m));
             std::vector<double> v;
             for (std::size_t j = 0; j < 3; ++j) v.push_back(r.number(m[j], q, -limit, limit));
             return v;
           };
           section(r, n[i], key, {
               {"at_s", [&](auto& m, auto& q) { e.at_s = r.number(m, q, 0, 3600); }},
               {"kind", [&](auto& m, auto& q) { e.kind = r.one_of(m, q, {"push", "friction", "tendon"}); }},
               {"force_n", [&](auto& m, auto& q) { e.force_n = vec3(m, q, 50); }},
               {"torque_nm", [&](auto& m, auto& q) { e.torque_nm = vec3(m, q, 1); }},
               {"duration_s", [&](auto& m, auto& q) { e.duration_s = r.number(m, q, 0, 10); }},
               {"friction_scale", [&](auto& m, auto& q) { e.friction_scale = r.number(m, q, 0, 10); }},
               {"tendon", [&](auto& m, auto& q) { e.tendon = r.one_of(m, q, {"thumb", "right", "left"}); }},
               {"lengthen_mm", [&](auto& m, auto& q) { e.lengthen_mm = r.number(m, q, -5, 5); }},
           });
           if (e.kind.empty()) r.fail(key + ".kind", "missing: push, friction or tendon");
           if (e.kind == "push" && !(e.duration_s > 0)) r.fail(key + ".duration_s", "a push needs a duration > 0");
           if (e.kind == "tendon" && e.tendon.empty()) r.fail(key + ".tendon", "missing: thumb, right or left");
           if (!s.events.empty() && e.at_s < s.events.back().at_s) r.fail(key + ".at_s", "events must be in order of at_s");
           s.events.push_back(e);
         }
       }},
      {"filter", [&](auto& n, auto& k) {
         section(r, n, k, {
             {"estimator", [&](auto& m, auto& q) { s.estimator = r.one_of(m, q, {"particle", "paper", "posterior"}); }},
             {"particles", [&](auto& m, auto& q) { s.particles = r.integer(m, q, 10, 10000000); }},
             {"explore_rad", [&](auto& m, auto& q) { s.explore_rad = r.number(m, q, 0.003, 0.2); }},
             {"sigma", [&](auto& m, auto& q) { s.sigma = r.number(m, q, 1e-5, 1.0); }},
             {"epsilon", [&](auto& m, auto& q) { s.epsilon = r.number(m, q, 1e-6, 10); }},
             {"max_iterations", [&](auto& m, auto& q) { s.max_iterations = r.integer(m, q, 1, 1000); }},
             {"held_out", [&](auto& m, auto& q) { s.held_out = r.integer(m, q, 0, 100); }},
             {"settle_s", [&](auto& m, auto& q) { s.settle_s = r.number(m, q, 0, 10); }},
             {"min_move_ratio", [&](auto& m, auto& q) { s.min_move_ratio = r.number(m, q, 0, 2); }},
             {"online", [&](auto& m, auto& q) { s.online = r.one_of(m, q, {"off", "rls", "kalman", "broyden", "particle"}); }},
             {"online_forgetting", [&](auto& m, auto& q) { s.online_forgetting = r.number(m, q, 0.5, 1); }},
             {"online_process_std", [&](auto& m, auto& q) { s.online_process_std = r.number(m, q, 0, 100); }},
             {"online_min_move_mm", [&](auto& m, auto& q) { s.online_min_move_mm = r.number(m, q, 0, 1); }},
             {"reidentify", [&](auto& m, auto& q) { s.reidentify = r.boolean(m, q); }},
             {"reid_threshold", [&](auto& m, auto& q) { s.reid_threshold = r.number(m, q, 0.01, 10); }},
             {"reid_window", [&](auto& m, auto& q) { s.reid_window = r.integer(m, q, 1, 1000); }},
             {"reid_max", [&](auto& m, auto& q) { s.reid_max = r.integer(m, q, 0, 100); }},
             {"reid_adopt", [&](auto& m, auto& q) { s.reid_adopt = r.one_of(m, q, {"better", "always"}); }},
         });
       }},
      {"control", [&](auto& n, auto& k) {
         section(r, n, k, {
             {"tolerance_mm", [&](auto& m, auto& q) { s.tolerance_mm = r.number(m, q, 0.01, 20); }},
             {"settle_mm", [&](auto& m, auto& q) { s.settle_mm = r.number(m, q, 0, 20); }},
             {"settle_steps", [&](auto& m, auto& q) { s.settle_steps = r.integer(m, q, 1, 10000); }},
             {"max_steps_per_waypoint", [&](auto& m, auto& q) { s.max_steps_per_waypoint = r.integer(m, q, 1, 10000); }},
             {"max_step_rad", [&](auto& m, auto& q) { s.max_step_rad = r.number(m, q, 0.0005, 0.5); }},
             {"spacing_mm", [&](auto& m, auto& q) { s.spacing_mm = r.number(m, q, 0.05, 50); }},
             {"period_s", [&](auto& m, auto& q) { s.period_s = r.number(m, q, 0.005, 5); }},
             {"range_rad", [&](auto& m, auto& q) { s.range_rad = r.number(m, q, 0.01, 3); }},
             {"abort_mm", [&](auto& m, auto& q) { s.abort_mm = r.number(m, q, 0.5, 100); }},
             {"grip_floor_nm", [&](auto& m, auto& q) { s.grip_floor_nm = r.number(m, q, 0, 5); }},
             {"grip_gain", [&](auto& m, auto& q) { s.grip_gain = r.number(m, q, 1e-4, 10); }},
             {"grip_ceiling_nm", [&](auto& m, auto& q) { s.grip_ceiling_nm = r.number(m, q, 0, 5); }},
             {"require_converged", [&](auto& m, auto& q) { s.require_converged = r.boolean(m, q); }},
         });
       }},
      {"path", [&](auto& n, auto& k) {
         have_path = true;
         section(r, n, k, {
             {"kind", [&](auto& m, auto& q) { s.path_kind = r.one_of(m, q, {"text", "letter", "heart", "star", "brush", "csv"}); }},
             {"text", [&](auto& m, auto& q) { s.text = r.text(m, q); }},
             {"height_mm", [&](auto& m, auto& q) { s.height_mm = r.number(m, q, 0.1, 100); }},
             {"width_mm", [&](auto& m, auto& q) { s.width_mm = r.number(m, q, 0.1, 100); }},
             {"size_mm", [&](auto& m, auto& q) { s.size_mm = r.number(m, q, 0.1, 100); }},
             {"tips", [&](auto& m, auto& q) { s.tips = r.integer(m, q, 3, 50); }},
             {"length_mm", [&](auto& m, auto& q) { s.length_mm = r.number(m, q, 0.1, 100); }},
             {"pitch_mm", [&](auto& m, auto& q) { s.pitch_mm = r.number(m, q, 0, 100); }},
             {"strokes", [&](auto& m, auto& q) { s.strokes = r.integer(m, q, 1, 100); }},
             {"file", [&](auto& m, auto& q) { s.csv = r.text(m, q); }},
             {"anchor", [&](auto& m, auto& q) { s.anchor = r.one_of(m, q, {"start", "centre"}); }},
         });
       }},
      {"grasp", [&](auto& n, auto& k) {
         section(r, n, k, {{"holding_tension_n", [&](auto& m, auto& q) { s.holding_tension_n = r.number(m, q, 1, 110); }}});
       }},
      {"realism", [&](auto& n, auto& k) {
         section(r, n, k, {
             {"pixel_noise", [&](auto& m, auto& q) { s.pixel_noise = r.number(m, q, 0, 50); }},
             {"blur", [&](auto& m, auto& q) { s.blur = r.number(m, q, 0, 10); }},
             {"light", [&](auto& m, auto& q) { s.light = r.number(m, q, 0.05, 3); }},
             {"servo_ticks_per_rev", [&](auto& m, auto& q) { s.servo_ticks_per_rev = r.number(m, q, 16, 1 << 20); }},
             {"deadband_ticks", [&](auto& m, auto& q) { s.deadband_ticks = r.integer(m, q, 0, 100); }},
             {"vary_grasp", [&](auto& m, auto& q) { s.vary_grasp = r.boolean(m, q); }},
             {"placement_mm", [&](auto& m, auto& q) { s.placement_mm = r.number(m, q, 0, 10); }},
             {"yaw_deg", [&](auto& m, auto& q) { s.yaw_deg = r.number(m, q, 0, 45); }},
             {"friction_frac", [&](auto& m, auto& q) { s.friction_frac = r.number(m, q, 0, 0.9); }},
             {"mass_frac", [&](auto& m, auto& q) { s.mass_frac = r.number(m, q, 0, 0.9); }},
             {"servo_offset_counts", [&](auto& m, auto& q) { s.servo_offset_counts = r.number(m, q, 0, 50); }},
         });
       }},
  });
  if (s.name.empty()) r.fail("name", "missing");
  // The name becomes a folder name (runs/<name>-<seed>/): nothing that leaves runs/ or that a
  // file system refuses.
  if (s.name.size() > 100) r.fail("name", "at most 100 characters; got " + std::to_string(s.name.size()));
  if (s.name[0] == '.' || s.name[0] == '-' ||
      s.name.find_first_not_of("ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789._-") != std::string::npos)
    r.fail("name", "letters, digits, '.', '_' and '-' only, not first '.' or '-' (it names the output folder); got '" + s.name + "'");
  if (!have_object) r.fail("object", "missing: the object URDF");
  if (!have_path || s.path_kind.empty()) r.fail("path.kind", "missing: text, heart, star, brush or csv");
  if (s.path_kind == "letter") s.path_kind = "text";
  if (s.path_kind == "text" && s.text.empty()) r.fail("path.text", "missing for a text path");
  if (s.text.size() > 100) r.fail("path.text", "at most 100 characters; got " + std::to_string(s.text.size()));
  if (s.path_kind == "csv" && s.csv.empty()) r.fail("path.file", "missing for a csv path");
  if (s.path_kind == "heart" && s.width_mm == 0) s.width_mm = s.height_mm;
  auto mm = [](double v) { return Reader::bound(v); };
  if (s.settle_mm > s.tolerance_mm)
    r.fail("control.settle_mm", "the tolerance at the segment ends must not be wider than control.tolerance_mm (" +
                                    mm(s.tolerance_mm) + "); got " + mm(s.settle_mm));
  if (s.grip_ceiling_nm > 0 && s.grip_ceiling_nm <= s.grip_floor_nm)
    r.fail("control.grip_ceiling_nm", "0 (off) or above control.grip_floor_nm (" + mm(s.grip_floor_nm) +
                                          " N m); got " + mm(s.grip_ceiling_nm));
  if (s.settle_mm > 0 && s.settle_mm < 0.01) r.fail("control.settle_mm", "0 (off) or at least 0.01; got " + mm(s.settle_mm));
  return s;
}

std::string resolved_scenario_yaml(const std::string& path, const std::vector<std::string>& sets) {
  YAML::Node root = load_yaml(path, "scenario file");
  if (!root.IsMap()) throw ScenarioError(path + ": a scenario is a map of keys");
  for (const auto& set : sets) apply_set(root, set, path);
  YAML::Emitter out;
  out << root;
  return out.c_str();
}

ScenarioError::ScenarioError(const std::string& message) : std::runtime_error(filter::one_line(message)) {}

std::uint64_t parse_uint64(const std::string& text) {
  const std::string expected = "expected a whole number from 0 to 18446744073709551615; got '" + text + "'";
  if (text.empty() || text.size() > 20 || text.find_first_not_of("0123456789") != std::string::npos) throw ScenarioError(expected);
  std::uint64_t v = 0;
  for (char c : text) {
    const std::uint64_t d = static_cast<std::uint64_t>(c - '0');
    if (v > (UINT64_MAX - d) / 10) throw ScenarioError(expected);
    v = v * 10 + d;
  }
  return v;
}

namespace {

namespace fs = std::filesystem;

// The first of `candidates` that exists, or a ScenarioError listing them all.
std::string first_existing(const std::vector<fs::path>& candidates, const std::string& context, const std::string& key,
                           const std::string& name) {
  std::vector<std::string> tried;
  for (const fs::path& c : candidates) {
    const std::string p = c.lexically_normal().string();
    if (std::find(tried.begin(), tried.end(), p) != tried.end()) continue;
    tried.push_back(p);
    std::error_code ec;
    if (fs::is_regular_file(c, ec)) return p;
  }
  std::string list;
  for (const auto& t : tried) list += (list.empty() ? "" : ", ") + t;
  throw ScenarioError(context + ": " + key + ": no such file '" + name + "' (tried " + list + ")");
}

}  // namespace

std::string repository_root() {
  if (const char* env = std::getenv("IJPF_ROOT"); env && *env) return env;
  return IJPF_SOURCE_DIR;
}

std::string find_file(const std::string& name, const std::string& key, const std::string& context) {
  const fs::path p(name);
  if (p.is_absolute()) return first_existing({p}, context, key, name);
  return first_existing({fs::current_path() / p, fs::path(repository_root()) / p}, context, key, name);
}

std::string find_scenario_file(const Scenario& s, const std::string& value, const std::string& key) {
  const fs::path p(value);
  if (p.is_absolute()) return first_existing({p}, s.source, key, value);
  std::vector<fs::path> candidates;
  if (s.set_on_command_line.count(key)) candidates.push_back(fs::current_path() / p);
  candidates.push_back(fs::absolute(fs::path(s.source)).parent_path() / p);
  candidates.push_back(fs::path(repository_root()) / p);
  return first_existing(candidates, s.source, key, value);
}

void resolve_files(Scenario* s) {
  if (s->files_resolved) return;
  s->object = find_scenario_file(*s, s->object, "object");
  s->hand = find_scenario_file(*s, s->hand, "hand");
  s->prior = find_scenario_file(*s, s->prior, "prior");
  if (s->path_kind == "csv") s->csv = find_scenario_file(*s, s->csv, "path.file");
  s->files_resolved = true;
}

}  // namespace ijpf::scenarios
