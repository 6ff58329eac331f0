#include "ijpf/scenarios/report.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <ctime>
#include <filesystem>
#include <map>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <sstream>

#include "ijpf/filter/io.h"
#include "ijpf/scenarios/paper.h"
#include "ijpf/scenarios/process.h"
#include "ijpf/scenarios/scenario.h"
#include "ijpf/scenarios/sweep.h"

namespace ijpf::scenarios {
namespace {

namespace fs = std::filesystem;

using Stat = Spread;
Stat stat(const std::vector<double>& v) { return spread(v); }
std::string pm(const Stat& s, int digits = 3) { return mean_pm_std(s, digits); }
std::string num(double v, int digits = 4) {
  if (!std::isfinite(v)) return "";
  char b[64];
  std::snprintf(b, sizeof b, "%.*f", digits, v);
  return b;
}
// A CSV field: quoted when it holds a comma, a quote or a line break.
std::string csv(const std::string& s) {
  if (s.find_first_of(",\"\n") == std::string::npos) return s;
  std::string q = "\"";
  for (char c : s) q += c == '"' ? std::string("\"\"") : std::string(1, c);
  return q + "\"";
}

// The figures of a run that the report sums up, by column name, with where metrics.json has them.
struct Figure {
  const char* column;
  std::vector<const char*> path;
};
const std::vector<Figure>& figures() {
  static const std::vector<Figure> f = {
      {"moves", {"identification", "iterations"}},
      {"path_error_mm", {"path_error_mm", "mean"}},
      {"waypoint_error_mm", {"waypoint_error_mm", "mean"}},
      {"resampled_waypoint_error_mm", {"resampled_waypoint_error_mm", "mean"}},
      {"step_result_x_mm", {"stepwise_error_mm", "step_result", "x", "mean"}},
      {"step_result_y_mm", {"stepwise_error_mm", "step_result", "y", "mean"}},
      {"step_result_z_mm", {"stepwise_error_mm", "step_result", "z", "mean"}},
      {"lag_x_mm", {"stepwise_error_mm", "lag", "x", "mean"}},
      {"lag_y_mm", {"stepwise_error_mm", "lag", "y", "mean"}},
      {"lag_z_mm", {"stepwise_error_mm", "lag", "z", "mean"}},
  };
  return f;
}
double figure(const nlohmann::json& m, const Figure& f) {
  const nlohmann::json* p = &m;
  for (const char* k : f.path) {
    if (!p->is_object() || !p->contains(k)) return NAN;
    p = &(*p)[k];
  }
  return p->is_number() ? p->get<double>() : NAN;
}

// How a run that has metrics ended.
void classify(ReportRun* r) {
  if (!r->metrics.is_object()) {
    r->status = "failed";
    r->why = r->exit_code >= 0 ? "exit " + std::to_string(r->exit_code) + ", no metrics.json" : "no metrics.json";
    if (!r->stderr_tail.empty()) r->why += ": " + r->stderr_tail.back();
    return;
  }
  const double reached = json_number(r->metrics, {"waypoints_reached"}), total = json_number(r->metrics, {"waypoints_total"});
  const bool stopped = r->metrics.contains("stopped") && r->metrics["stopped"].is_string();
  if (r->exit_code > 1) {
    r->status = "failed";
    r->why = "exit " + std::to_string(r->exit_code);
    if (stopped) r->why += ", stopped: " + r->metrics["stopped"].get<std::string>();
    else if (!r->stderr_tail.empty()) r->why += ": " + r->stderr_tail.back();
  } else if (stopped || !(std::isfinite(reached) && std::isfinite(total) && total > 0 && reached == total)) {
    r->status = "incomplete";
    r->why = stopped ? "stopped: " + r->metrics["stopped"].get<std::string>()
                     : (std::isfinite(reached) ? std::to_string(static_cast<long long>(reached)) : std::string("?")) + " of " +
                           (std::isfinite(total) ? std::to_string(static_cast<long long>(total)) : std::string("?")) + " waypoints reached";
  } else {
    r->status = "completed";
  }
}

// A strip chart: one column per scenario and group, a dot per seed, the mean and +-1 std as a
// bar; the paper's figure as a red mark where it has one.
struct Column {
  std::string label;
  int group = 0;
  std::vector<double> values;
  double paper = NAN, paper_std = NAN;
};
cv::Mat strip_chart(const std::string& title, const std::string& unit, const std::vector<Column>& cols,
                    const std::vector<std::string>& groups) {
  const int w_col = 70, left = 80, right = 30, top = 60, plot_h = 360, bottom = 150;
  const int width = std::max(480, left + right + w_col * static_cast<int>(cols.size()));
  const int height = top + plot_h + bottom;
  cv::Mat img(height, width, CV_8UC3, cv::Scalar(255, 255, 255));
  double hi = 0;
  for (const auto& c : cols) {
    for (double v : c.values)
      if (std::isfinite(v)) hi = std::max(hi, v);
    if (std::isfinite(c.paper)) hi = std::max(hi, c.paper + (std::isfinite(c.paper_std) ? c.paper_std : 0));
  }
  if (hi <= 0) hi = 1;
  // A round top: 1, 2 or 5 times a power of ten.
  const double mag = std::pow(10.0, std::floor(std::log10(hi)));
  double top_v = mag;
  for (double m : {1.0, 2.0, 5.0, 10.0})
    if (m * mag >= hi) {
      top_v = m * mag;
      break;
    }
  auto y_of = [&](double v) { return top + plot_h - static_cast<int>(std::lround(v / top_v * plot_h)); };
  const cv::Scalar black(0, 0, 0), grey(200, 200, 200), red(40, 40, 220);
  const cv::Scalar palette[] = {{180, 100, 30}, {40, 150, 40}, {30, 120, 220}, {150, 60, 150}, {100, 100, 100}, {160, 160, 30}};
  for (int t = 0; t <= 5; ++t) {
    const double v = top_v * t / 5;
    const int y = y_of(v);
    cv::line(img, {left, y}, {width - right, y}, grey, 1);
    cv::putText(img, num(v, top_v < 0.1 ? 3 : top_v < 10 ? 2 : 0), {8, y + 5}, cv::FONT_HERSHEY_SIMPLEX, 0.45, black, 1, cv::LINE_AA);
  }
  cv::line(img, {left, top}, {left, top + plot_h}, black, 1);
  cv::line(img, {left, top + plot_h}, {width - right, top + plot_h}, black, 1);
  cv::putText(img, title + " (" + unit + ")", {left, 30}, cv::FONT_HERSHEY_SIMPLEX, 0.6, black, 1, cv::LINE_AA);
  for (std::size_t i = 0; i < cols.size(); ++i) {
    const Column& c = cols[i];
    const int x = left + w_col / 2 + static_cast<int>(i) * w_col;
    const cv::Scalar colour = palette[c.group % 6];
    const Stat s = stat(c.values);
    int k = 0;
    for (double v : c.values) {
      if (!std::isfinite(v)) continue;
      const int dx = (k % 5 - 2) * 4;  // spread the seeds' dots a little, in a fixed pattern
      cv::circle(img, {x - 10 + dx, y_of(v)}, 3, colour, cv::FILLED, cv::LINE_AA);
      ++k;
    }
    if (s.n > 0) {
      cv::line(img, {x + 8, y_of(std::max(0.0, s.mean - s.std))}, {x + 8, y_of(s.mean + s.std)}, black, 1, cv::LINE_AA);
      cv::line(img, {x + 2, y_of(s.mean)}, {x + 14, y_of(s.mean)}, black, 2, cv::LINE_AA);
    }
    if (std::isfinite(c.paper)) {
      const int y = y_of(c.paper);
      cv::line(img, {x + 16, y - 5}, {x + 26, y + 5}, red, 2, cv::LINE_AA);
      cv::line(img, {x + 16, y + 5}, {x + 26, y - 5}, red, 2, cv::LINE_AA);
    }
    // The column's label, written downwards.
    int baseline = 0;
    const cv::Size ts = cv::getTextSize(c.label, cv::FONT_HERSHEY_SIMPLEX, 0.42, 1, &baseline);
    cv::Mat label(ts.height + baseline + 4, ts.width + 4, CV_8UC3, cv::Scalar(255, 255, 255));
    cv::putText(label, c.label, {2, ts.height + 2}, cv::FONT_HERSHEY_SIMPLEX, 0.42, black, 1, cv::LINE_AA);
    cv::Mat turned;
    cv::rotate(label, turned, cv::ROTATE_90_CLOCKWISE);
    const int lx = x - turned.cols / 2, ly = top + plot_h + 6;
    const int lw = std::min(turned.cols, width - lx), lh = std::min(turned.rows, height - ly - 2);
    if (lx >= 0 && lw > 0 && lh > 0) turned(cv::Rect(0, 0, lw, lh)).copyTo(img(cv::Rect(lx, ly, lw, lh)));
  }
  // The legend: the groups' colours, the bar, the paper's mark.
  int lx = left + 230;
  cv::putText(img, "dot: a seed; bar: mean +- std;", {left, 50}, cv::FONT_HERSHEY_SIMPLEX, 0.4, black, 1, cv::LINE_AA);
  cv::putText(img, "x: the paper", {lx, 50}, cv::FONT_HERSHEY_SIMPLEX, 0.4, red, 1, cv::LINE_AA);
  lx += 110;
  if (groups.size() > 1)
    for (std::size_t g = 0; g < groups.size() && lx < width - 40; ++g) {
      cv::circle(img, {lx, 46}, 4, palette[g % 6], cv::FILLED, cv::LINE_AA);
      cv::putText(img, groups[g], {lx + 8, 50}, cv::FONT_HERSHEY_SIMPLEX, 0.4, black, 1, cv::LINE_AA);
      int b = 0;
      lx += 24 + cv::getTextSize(groups[g], cv::FONT_HERSHEY_SIMPLEX, 0.4, 1, &b).width;
    }
  return img;
}

}  // namespace

Spread spread(const std::vector<double>& v) {
  Spread s;
  double sum = 0;
  for (double x : v)
    if (std::isfinite(x)) sum += x, ++s.n;
  if (s.n == 0) return s;
  s.mean = sum / s.n;
  double var = 0;
  for (double x : v)
    if (std::isfinite(x)) var += (x - s.mean) * (x - s.mean);
  s.std = std::sqrt(var / s.n);
  return s;
}

std::string mean_pm_std(const Spread& s, int digits) {
  if (s.n == 0) return "-";
  char b[64];
  std::snprintf(b, sizeof b, "%.*f +- %.*f", digits, s.mean, digits, s.std);
  return b;
}

std::vector<ReportRun> collect_runs(const std::string& dir) {
  std::vector<ReportRun> runs;
  const fs::path manifest = fs::path(dir) / "manifest.json";
  if (fs::exists(manifest)) {
    const Sweep sw = read_manifest(manifest.string());
    for (const SweepRun& s : sw.runs) {
      ReportRun r;
      r.id = s.id;
      r.group = s.group;
      r.stem = s.stem;
      r.seed = s.seed;
      r.metrics = read_json_file((fs::path(dir) / s.id / "metrics.json").string());
      if (!r.metrics.is_object()) r.metrics = nullptr;
      r.scenario = r.metrics.is_object() && r.metrics.contains("scenario") && r.metrics["scenario"].is_string()
                       ? r.metrics["scenario"].get<std::string>()
                       : s.stem;
      const RunResult res = read_result(dir, s);
      if (!res.present && !r.metrics.is_object()) {
        r.status = "not run";
        r.why = "not run (yet)";
      } else {
        r.exit_code = res.present ? res.exit_code : -1;
        r.stderr_tail = res.stderr_tail;
        if (res.present && res.settings != s.settings) {
          r.status = "not run";
          r.why = "its folder holds a run of other settings";
          r.metrics = nullptr;
        } else {
          classify(&r);
        }
      }
      runs.push_back(std::move(r));
    }
    return runs;
  }
  if (!fs::is_directory(dir)) throw ScenarioError(dir + ": not a folder");
  std::vector<fs::path> found;
  for (auto it = fs::recursive_directory_iterator(dir, fs::directory_options::skip_permission_denied);
       it != fs::recursive_directory_iterator(); ++it)
    if (it->is_regular_file() && it->path().filename() == "metrics.json") found.push_back(it->path());
  std::sort(found.begin(), found.end());
  for (const auto& f : found) {
    ReportRun r;
    const fs::path folder = f.parent_path();
    r.id = fs::relative(folder, dir).string();
    const fs::path above = fs::relative(folder.parent_path(), dir);
    r.group = above.empty() || above == "." ? "runs" : above.string();
    r.metrics = read_json_file(f.string());
    if (!r.metrics.is_object()) {
      r.metrics = nullptr;
      r.scenario = folder.filename().string();
      r.status = "failed";
      r.why = "metrics.json is not whole JSON";
      runs.push_back(std::move(r));
      continue;
    }
    r.scenario = r.metrics.contains("scenario") && r.metrics["scenario"].is_string() ? r.metrics["scenario"].get<std::string>()
                                                                                      : folder.filename().string();
    if (r.metrics.contains("seed") && r.metrics["seed"].is_number_unsigned()) r.seed = r.metrics["seed"].get<std::uint64_t>();
    classify(&r);
    runs.push_back(std::move(r));
  }
  return runs;
}

ReportFiles write_report(const std::string& dir, const std::string& command) {
  const std::vector<ReportRun> runs = collect_runs(dir);
  if (runs.empty()) throw ScenarioError(dir + ": no runs here (no manifest.json and no metrics.json below it)");
  ReportFiles out;
  // Groups and scenarios in the order they first appear.
  std::vector<std::string> groups;
  std::vector<std::pair<std::string, std::string>> rows;  // group, scenario
  for (const auto& r : runs) {
    if (std::find(groups.begin(), groups.end(), r.group) == groups.end()) groups.push_back(r.group);
    if (std::find(rows.begin(), rows.end(), std::make_pair(r.group, r.scenario)) == rows.end()) rows.push_back({r.group, r.scenario});
  }
  std::stable_sort(rows.begin(), rows.end(), [&](const auto& a, const auto& b) {
    return std::find(groups.begin(), groups.end(), a.first) < std::find(groups.begin(), groups.end(), b.first);
  });
  for (const auto& r : runs) {
    ++out.runs;
    if (r.status == "completed") ++out.completed;
    else if (r.status == "incomplete") ++out.incomplete;
    else if (r.status == "failed") ++out.failed;
    else ++out.not_run;
  }
  auto paper_of = [&](const std::string& scenario) -> const PaperRow* {
    for (const auto& r : runs)
      if (r.scenario == scenario && !r.stem.empty()) return paper_row(r.stem);
    return paper_row(scenario);
  };

  char date[32];
  const std::time_t t = std::time(nullptr);
  std::strftime(date, sizeof date, "%Y-%m-%d", std::gmtime(&t));
  std::ostringstream md, csv_out, runs_csv;
  md << "# Report: " << dir << "\n\n"
     << "`" << command << "` (" << date << "). " << out.runs << " runs: " << out.completed << " completed (every waypoint reached), "
     << out.incomplete << " ran without completing, " << out.failed << " failed, " << out.not_run << " not run.\n\n"
     << "Per scenario and group: runs that reached every waypoint, then mean +- std over those runs (seeds) of each "
        "run's figure: identification moves; the path error; the waypoint error at the shape's defining points (section "
        "IV-D) and at every resampled waypoint; the stepwise error per axis in both readings (docs/scenarios.md: "
        "`step_result`, `lag`). Table II's mean +- std (over the steps of one trial) beside its rows. mm.\n\n"
     << "| group | scenario | completed | moves | path error | waypoint error (segment ends) | waypoint error (every waypoint) | "
        "step_result x, y, z | lag x, y, z | Table II x, y, z | at or below Table II: step_result / lag |\n"
     << "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |\n";
  csv_out << "group,scenario,runs,completed";
  for (const auto& f : figures()) csv_out << "," << f.column << "_mean," << f.column << "_std";
  csv_out << ",paper_x_mm,paper_y_mm,paper_z_mm\n";
  std::map<std::string, std::vector<double>> moves_by_group;
  std::map<std::string, std::array<double, 3>> icra_by_group;  // pooled count, sum, sum of squares
  std::vector<std::pair<std::string, std::string>> time_rows;
  for (const auto& [group, scenario] : rows) {
    std::vector<const ReportRun*> all, ok;
    for (const auto& r : runs)
      if (r.group == group && r.scenario == scenario) {
        all.push_back(&r);
        if (r.status == "completed") ok.push_back(&r);
      }
    std::vector<Stat> s;
    for (const auto& f : figures()) {
      std::vector<double> v;
      for (const ReportRun* r : ok) v.push_back(figure(r->metrics, f));
      s.push_back(stat(v));
    }
    for (const ReportRun* r : ok) moves_by_group[group].push_back(figure(r->metrics, figures()[0]));
    const PaperRow* paper = paper_of(scenario);
    if (paper && paper->icra)
      for (const ReportRun* r : ok) {
        const double n = json_number(r->metrics, {"waypoint_error_mm", "count"}), mu = json_number(r->metrics, {"waypoint_error_mm", "mean"}),
                     sd = json_number(r->metrics, {"waypoint_error_mm", "std"});
        auto& acc = icra_by_group[group];
        if (n > 0 && std::isfinite(mu) && std::isfinite(sd)) acc[0] += n, acc[1] += n * mu, acc[2] += n * (sd * sd + mu * mu);
      }
    std::string paper_text = "-", below = "-";
    if (paper) {
      char b[128];
      std::snprintf(b, sizeof b, "%.3f +- %.3f, %.3f +- %.3f, %.3f +- %.3f", paper->mean[0], paper->std[0], paper->mean[1],
                    paper->std[1], paper->mean[2], paper->std[2]);
      paper_text = b;
      std::string bs, bl;
      for (int a = 0; a < 3; ++a) {
        const char* axis[3] = {"x", "y", "z"};
        bs += std::string(a ? " " : "") + (s[4 + a].n && s[4 + a].mean <= paper->mean[a] ? axis[a] : "-");
        bl += std::string(a ? " " : "") + (s[7 + a].n && s[7 + a].mean <= paper->mean[a] ? axis[a] : "-");
      }
      below = bs + " / " + bl;
    }
    md << "| " << group << " | " << scenario << (paper ? std::string(" (") + paper->label + ")" : "") << " | " << ok.size() << "/"
       << all.size() << " | " << pm(s[0], 1) << " | " << pm(s[1]) << " | " << pm(s[2]) << " | " << pm(s[3]) << " | " << pm(s[4])
       << ", " << pm(s[5]) << ", " << pm(s[6]) << " | " << pm(s[7]) << ", " << pm(s[8]) << ", " << pm(s[9]) << " | " << paper_text
       << " | " << below << " |\n";
    csv_out << csv(group) << "," << csv(scenario) << "," << all.size() << "," << ok.size();
    for (const auto& x : s) csv_out << "," << num(x.mean) << "," << num(x.std);
    for (int a = 0; a < 3; ++a) csv_out << "," << (paper ? num(paper->mean[a], 3) : "");
    csv_out << "\n";
    // Time: not in the table above, which two runs of the same sweep on different machines give alike.
    std::vector<double> wall, speed;
    for (const ReportRun* r : all)
      if (r->metrics.is_object()) {
        const double w = json_number(r->metrics, {"wall_time_s"}), sim = json_number(r->metrics, {"sim_time_s"});
        wall.push_back(w);
        speed.push_back(w > 0 ? sim / w : NAN);
      }
    time_rows.push_back({group + " | " + scenario, pm(stat(wall), 1) + " | " + pm(stat(speed), 1)});
  }
  md << "\nIdentification over the completed runs (paper, section IV-A: " << kPaperIdentification[0] << " +- "
     << kPaperIdentification[1] << " iterations):";
  for (std::size_t i = 0; i < groups.size(); ++i)
    md << (i ? "; " : " ") << groups[i] << " " << pm(stat(moves_by_group[groups[i]]), 2) << " moves";
  md << ".\n";
  for (const auto& g : groups) {
    const auto it = icra_by_group.find(g);
    if (it == icra_by_group.end() || it->second[0] <= 0) continue;
    const auto& a = it->second;
    const double mu = a[1] / a[0], sd = std::sqrt(std::max(0.0, a[2] / a[0] - mu * mu));
    char b[256];
    std::snprintf(b, sizeof b,
                  "\nWaypoint error at the ICRA letters' segment ends, %s, pooled from each run's count, mean and std: %.3f +- %.3f "
                  "mm over %d points (paper, section IV-D: %.3f +- %.3f).\n",
                  g.c_str(), mu, sd, static_cast<int>(a[0]), kPaperWaypointMm[0], kPaperWaypointMm[1]);
    md << b;
  }
  std::vector<std::string> not_done;
  for (const auto& r : runs)
    if (r.status != "completed") not_done.push_back(r.id + ": " + r.status + (r.why.empty() ? "" : " (" + r.why + ")"));
  if (!not_done.empty()) {
    md << "\nRuns that did not complete:\n";
    for (const auto& l : not_done) md << "- " << l << "\n";
  }
  md << "\nTime (wall seconds of each run, and its simulated time over that; these depend on the machine):\n\n"
     << "| group | scenario | wall time (s) | x real time |\n| --- | --- | --- | --- |\n";
  for (const auto& [k, v] : time_rows) md << "| " << k << " | " << v << " |\n";

  runs_csv << "id,group,scenario,seed,status,exit_code";
  for (const auto& f : figures()) runs_csv << "," << f.column;
  runs_csv << ",wall_time_s,sim_time_s,why\n";
  for (const auto& r : runs) {
    runs_csv << csv(r.id) << "," << csv(r.group) << "," << csv(r.scenario) << "," << r.seed << "," << r.status << ","
             << (r.exit_code >= 0 ? std::to_string(r.exit_code) : "");
    for (const auto& f : figures()) runs_csv << "," << (r.metrics.is_object() ? num(figure(r.metrics, f)) : "");
    runs_csv << "," << (r.metrics.is_object() ? num(json_number(r.metrics, {"wall_time_s"}), 3) : "") << ","
             << (r.metrics.is_object() ? num(json_number(r.metrics, {"sim_time_s"}), 3) : "") << "," << csv(r.why) << "\n";
  }

  // The plots: the spread over seeds of the figures the paper reports.
  const fs::path plots = fs::path(dir) / "report";
  fs::create_directories(plots);
  struct Plot {
    const char* file;
    const char* title;
    const char* unit;
    int figure;
    int paper_axis;  // -1: none; 0..2: Table II's axis; 3: section IV-A's identification
  };
  const Plot plot_list[] = {
      {"moves.png", "Identification moves", "moves", 0, 3},
      {"path_error.png", "Path error", "mm", 1, -1},
      {"waypoint_error.png", "Waypoint error at the segment ends", "mm", 2, -1},
      {"step_result_x.png", "Stepwise error x (step_result)", "mm", 4, 0},
      {"step_result_y.png", "Stepwise error y (step_result)", "mm", 5, 1},
      {"step_result_z.png", "Stepwise error z (step_result)", "mm", 6, 2},
  };
  for (const Plot& p : plot_list) {
    std::vector<Column> cols;
    for (const auto& [group, scenario] : rows) {
      Column c;
      const PaperRow* paper = paper_of(scenario);
      c.label = (paper ? std::string(paper->label) : scenario) + (groups.size() > 1 ? " " + group : "");
      c.group = static_cast<int>(std::find(groups.begin(), groups.end(), group) - groups.begin());
      for (const auto& r : runs)
        if (r.group == group && r.scenario == scenario && r.status == "completed") c.values.push_back(figure(r.metrics, figures()[p.figure]));
      if (p.paper_axis == 3) c.paper = kPaperIdentification[0], c.paper_std = kPaperIdentification[1];
      else if (p.paper_axis >= 0 && paper) c.paper = paper->mean[p.paper_axis];
      cols.push_back(c);
    }
    const cv::Mat img = strip_chart(p.title, p.unit, cols, groups);
    const std::string file = (plots / p.file).string(), tmp = (plots / (std::string(".") + p.file + ".tmp.png")).string();
    if (!cv::imwrite(tmp, img)) throw std::runtime_error(file + ": could not write");
    fs::rename(tmp, file);
    out.plots.push_back(file);
  }
  md << "\nPlots: ";
  for (const Plot& p : plot_list) md << "[" << p.title << "](report/" << p.file << ") ";
  md << "\n";

  out.markdown = (fs::path(dir) / "report.md").string();
  out.csv = (fs::path(dir) / "report.csv").string();
  out.runs_csv = (fs::path(dir) / "runs.csv").string();
  filter::write_file_atomically(out.markdown, md.str());
  filter::write_file_atomically(out.csv, csv_out.str());
  filter::write_file_atomically(out.runs_csv, runs_csv.str());
  return out;
}

}  // namespace ijpf::scenarios
