// Reading validated YAML files (scenarios, hardware files): every key known, every value
// checked, a one-line ScenarioError naming the file and the key otherwise.
#pragma once

#include <yaml-cpp/yaml.h>

#include <cmath>
#include <cstdint>
#include <functional>
#include <map>
#include <set>
#include <sstream>
#include <string>

#include "ijpf/scenarios/scenario.h"

namespace ijpf::scenarios {

// What a node holds, for messages: 'text', a list, a map, nothing.
std::string describe(const YAML::Node& n);

struct Reader {
  const std::string& file;
  [[noreturn]] void fail(const std::string& key, const std::string& what) const {
    throw ScenarioError(file + ": " + key + ": " + what);
  }
  double number(const YAML::Node& n, const std::string& key, double lo, double hi) const {
    double v = 0;
    try {
      v = n.as<double>();
    } catch (const YAML::Exception&) {
      fail(key, "expected a number; got " + describe(n));
    }
    if (!std::isfinite(v) || v < lo || v > hi)
      fail(key, "must be between " + bound(lo) + " and " + bound(hi) + "; got " + n.Scalar());
    return v;
  }
  // A bound as written in a file: 1 and 0.0005, not 1.000000 and 0.000500.
  static std::string bound(double v) {
    std::ostringstream s;
    s << v;
    return s.str();
  }
  int integer(const YAML::Node& n, const std::string& key, int lo, int hi) const {
    const double v = number(n, key, lo, hi);
    if (v != std::floor(v)) fail(key, "expected a whole number; got " + n.Scalar());
    return static_cast<int>(v);
  }
  bool boolean(const YAML::Node& n, const std::string& key) const {
    if (n.IsScalar()) {
      const std::string v = n.Scalar();
      if (v == "true") return true;
      if (v == "false") return false;
    }
    fail(key, "expected true or false; got " + describe(n));
  }
  std::string text(const YAML::Node& n, const std::string& key) const {
    if (!n.IsScalar()) fail(key, "expected text; got " + describe(n));
    return n.Scalar();
  }
  // A whole number in 0 .. 2^64 - 1, read from its digits (a double would round and saturate).
  std::uint64_t uint64(const YAML::Node& n, const std::string& key) const {
    if (!n.IsScalar()) fail(key, "expected a whole number from 0 to 18446744073709551615; got " + describe(n));
    try {
      return parse_uint64(n.Scalar());
    } catch (const ScenarioError& e) {
      fail(key, e.what());
    }
  }
  std::string one_of(const YAML::Node& n, const std::string& key, const std::set<std::string>& allowed) const {
    const std::string v = text(n, key);
    if (!allowed.count(v)) {
      std::string list;
      for (const auto& a : allowed) list += (list.empty() ? "" : ", ") + a;
      fail(key, "expected one of " + list + "; got '" + v + "'");
    }
    return v;
  }
};

using Handler = std::function<void(const YAML::Node&, const std::string&)>;

// Calls the handler of every key in `node`; an unknown key is an error listing the known ones.
void section(const Reader& r, const YAML::Node& node, const std::string& prefix,
             const std::map<std::string, Handler>& keys);
// `--set a.b=value` applied to the loaded tree before validation.
void apply_set(YAML::Node root, const std::string& set, const std::string& file);
// The file as YAML; errors name it.
YAML::Node load_yaml(const std::string& path, const std::string& what);

}  // namespace ijpf::scenarios
