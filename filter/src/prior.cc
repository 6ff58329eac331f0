#include "ijpf/filter/prior.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "ijpf/filter/io.h"

namespace ijpf::filter {
namespace {

using nlohmann::json;

constexpr const char* kFormat = "ijpf.prior";
constexpr int kVersion = 1;

[[noreturn]] void fail(const std::string& source, const std::string& field,
                       const std::string& what) {
  std::string line = source + ": " + field + ": " + what;
  for (char& c : line)
    if (c == '\n' || c == '\r') c = ' ';  // one line, whatever the parser quoted
  throw PriorError(line);
}

std::string shape_of(const json& j) {
  if (!j.is_array()) return std::string("a ") + j.type_name();
  std::ostringstream os;
  os << j.size() << " rows";
  return os.str();
}

Eigen::MatrixXd read_matrix(const json& doc, const char* field, int rows, int cols,
                            const std::string& source) {
  if (!doc.contains(field)) fail(source, field, "missing");
  const json& m = doc.at(field);
  if (!m.is_array() || static_cast<int>(m.size()) != rows)
    fail(source, field,
         "expected " + std::to_string(rows) + " rows (one per actuator), got " + shape_of(m));
  Eigen::MatrixXd out(rows, cols);
  for (int a = 0; a < rows; ++a) {
    const json& row = m[a];
    const std::string where = std::string(field) + "[" + std::to_string(a) + "]";
    if (!row.is_array() || static_cast<int>(row.size()) != cols)
      fail(source, where,
           "expected " + std::to_string(cols) + " numbers (pose_dims), got " +
               (row.is_array() ? std::to_string(row.size()) + " values"
                               : std::string("a ") + row.type_name()));
    for (int j = 0; j < cols; ++j) {
      const json& v = row[j];
      const std::string cell = where + "[" + std::to_string(j) + "]";
      if (!v.is_number()) fail(source, cell, std::string("expected a number, got ") + v.dump());
      out(a, j) = v.get<double>();
    }
  }
  return out;
}

}  // namespace

PriorError::PriorError(const std::string& message) : std::runtime_error(one_line(message)) {}

void validate_prior(const Prior& p, const std::string& source) {
  const int rows = static_cast<int>(p.mean.rows()), cols = static_cast<int>(p.mean.cols());
  if (rows < 1) fail(source, "mean", "expected at least one actuator row");
  if (cols != 3 && cols != 6)
    fail(source, "pose_dims", "expected 3 (position) or 6 (position and rotation), got " +
                                  std::to_string(cols));
  if (p.std.rows() != rows || p.std.cols() != cols)
    fail(source, "std",
         "expected the shape of mean (" + std::to_string(rows) + " x " + std::to_string(cols) +
             "), got " + std::to_string(p.std.rows()) + " x " + std::to_string(p.std.cols()));
  if (!p.actuators.empty() && static_cast<int>(p.actuators.size()) != rows)
    fail(source, "actuators",
         "expected " + std::to_string(rows) + " names (one per row), got " +
             std::to_string(p.actuators.size()));
  for (int a = 0; a < rows; ++a)
    for (int j = 0; j < cols; ++j) {
      const std::string cell = "[" + std::to_string(a) + "][" + std::to_string(j) + "]";
      if (!std::isfinite(p.mean(a, j)))
        fail(source, "mean" + cell, "expected a finite number, got " + std::to_string(p.mean(a, j)));
      if (!std::isfinite(p.std(a, j)))
        fail(source, "std" + cell, "expected a finite number, got " + std::to_string(p.std(a, j)));
      if (!(p.std(a, j) > 0.0))
        fail(source, "std" + cell, "expected a standard deviation > 0, got " +
                                       std::to_string(p.std(a, j)));
      // A bound no hand comes near (a million actuator rad per POM metre is a radian per
      // micrometre): beyond it the weights of any real move underflow and nothing is learnt.
      char got[32];
      std::snprintf(got, sizeof got, "%g", std::max(std::abs(p.mean(a, j)), p.std(a, j)));
      if (std::abs(p.mean(a, j)) > kMaxPriorEntry || p.std(a, j) > kMaxPriorEntry)
        fail(source, (std::abs(p.mean(a, j)) > kMaxPriorEntry ? "mean" : "std") + cell,
             std::string("expected at most 1e6 in size (actuator rad per POM m or rad), got ") + got);
    }
  if (p.samples < 0) fail(source, "samples", "expected a count >= 0");
}

Prior parse_prior(const std::string& text, const std::string& source) {
  json doc;
  try {
    doc = json::parse(text);
  } catch (const json::parse_error& e) {
    fail(source, "(file)", std::string("not valid JSON: ") + e.what());
  } catch (const json::out_of_range& e) {
    fail(source, "(file)", std::string("a number is not finite in double precision: ") + e.what());
  }
  if (!doc.is_object()) fail(source, "(file)", "expected a JSON object at the top");
  static const char* const kKnown[] = {"format", "version", "hand", "samples", "actuators",
                                       "pose_dims", "units", "generator", "mean", "std"};
  for (const auto& item : doc.items()) {
    bool known = false;
    for (const char* k : kKnown) known = known || item.key() == k;
    if (!known) fail(source, item.key(), "unknown field (see docs/prior-format.md)");
  }
  auto need = [&](const char* field) -> const json& {
    if (!doc.contains(field)) fail(source, field, "missing");
    return doc.at(field);
  };
  const json& format = need("format");
  if (!format.is_string() || format.get<std::string>() != kFormat)
    fail(source, "format", std::string("expected \"") + kFormat + "\", got " + format.dump());
  const json& version = need("version");
  if (!version.is_number_integer() || version.get<int>() != kVersion)
    fail(source, "version", "expected " + std::to_string(kVersion) + ", got " + version.dump());

  Prior p;
  const json& hand = need("hand");
  if (!hand.is_string()) fail(source, "hand", "expected a string, got " + hand.dump());
  p.hand = hand.get<std::string>();
  const json& samples = need("samples");
  if (!samples.is_number_integer() || samples.get<int64_t>() < 0)
    fail(source, "samples", "expected an integer >= 0, got " + samples.dump());
  p.samples = samples.get<int64_t>();
  const json& names = need("actuators");
  if (!names.is_array() || names.empty())
    fail(source, "actuators", "expected a non-empty list of actuator names, got " + names.dump());
  for (const auto& n : names) {
    if (!n.is_string()) fail(source, "actuators", "expected names (strings), got " + n.dump());
    p.actuators.push_back(n.get<std::string>());
  }
  const json& dims = need("pose_dims");
  if (!dims.is_number_integer() || (dims.get<int>() != 3 && dims.get<int>() != 6))
    fail(source, "pose_dims", "expected 3 or 6, got " + dims.dump());
  if (doc.contains("generator")) {
    if (!doc["generator"].is_string())
      fail(source, "generator", "expected a string, got " + doc["generator"].dump());
    p.generator = doc["generator"].get<std::string>();
  }
  const int rows = static_cast<int>(p.actuators.size());
  const int cols = dims.get<int>();
  p.mean = read_matrix(doc, "mean", rows, cols, source);
  p.std = read_matrix(doc, "std", rows, cols, source);
  validate_prior(p, source);
  return p;
}

Prior load_prior(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) fail(path, "(file)", "cannot open for reading");
  std::ostringstream text;
  text << in.rdbuf();
  return parse_prior(text.str(), path);
}

std::string prior_to_json(const Prior& p) {
  json doc;
  doc["format"] = kFormat;
  doc["version"] = kVersion;
  doc["hand"] = p.hand;
  doc["samples"] = p.samples;
  doc["actuators"] = p.actuators;
  doc["pose_dims"] = p.pose_dims();
  doc["units"] = p.pose_dims() == 3
                     ? "actuator rad per POM m (x, y, z in the camera frame)"
                     : "actuator rad per POM m (x, y, z) and per POM rad (rotation vector)";
  if (!p.generator.empty()) doc["generator"] = p.generator;
  for (const char* field : {"mean", "std"}) {
    const Eigen::MatrixXd& m = std::string(field) == "mean" ? p.mean : p.std;
    json rows = json::array();
    for (int a = 0; a < m.rows(); ++a) {
      json row = json::array();
      for (int j = 0; j < m.cols(); ++j) row.push_back(m(a, j));
      rows.push_back(row);
    }
    doc[field] = rows;
  }
  return doc.dump(2) + "\n";
}

void save_prior(const Prior& p, const std::string& path) {
  Prior checked = p;
  if (checked.actuators.empty())
    for (int a = 0; a < p.actuator_count(); ++a)
      checked.actuators.push_back("actuator" + std::to_string(a));
  validate_prior(checked, path);
  write_file_atomically(path, prior_to_json(checked));
}

PriorAccumulator::PriorAccumulator(int actuators, int pose_dims)
    : mean_(Eigen::MatrixXd::Zero(actuators, pose_dims)),
      m2_(Eigen::MatrixXd::Zero(actuators, pose_dims)) {}

void PriorAccumulator::add(const Eigen::MatrixXd& x) {
  ++count_;
  const Eigen::MatrixXd delta = x - mean_;
  mean_ += delta / static_cast<double>(count_);
  m2_.array() += delta.array() * (x - mean_).array();
}

void PriorAccumulator::merge(const PriorAccumulator& o) {
  if (o.count_ == 0) return;
  if (count_ == 0) {
    *this = o;
    return;
  }
  const double na = static_cast<double>(count_), nb = static_cast<double>(o.count_);
  const double n = na + nb;
  const Eigen::MatrixXd delta = o.mean_ - mean_;
  mean_ += delta * (nb / n);
  m2_ += o.m2_ + (delta.array().square() * (na * nb / n)).matrix();
  count_ += o.count_;
}

Eigen::MatrixXd PriorAccumulator::std() const {
  if (count_ < 2) throw PriorError("prior statistics: need at least 2 samples, got " +
                                   std::to_string(count_));
  return (m2_ / static_cast<double>(count_ - 1)).array().sqrt().matrix();
}

}  // namespace ijpf::filter
