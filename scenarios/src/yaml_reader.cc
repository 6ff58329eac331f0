#include "yaml_reader.h"

#include <set>
#include <vector>

namespace ijpf::scenarios {

void section(const Reader& r, const YAML::Node& node, const std::string& prefix,
             const std::map<std::string, Handler>& keys) {
  if (!node.IsMap()) r.fail(prefix, "expected a map of keys; got " + describe(node));
  std::set<std::string> seen;
  for (const auto& kv : node) {
    if (!kv.first.IsScalar()) r.fail(prefix.empty() ? "(top level)" : prefix, "a key must be a name; got " + describe(kv.first));
    const std::string k = kv.first.Scalar();
    const std::string full = prefix.empty() ? k : prefix + "." + k;
    // YAML leaves a repeated key to the reader; here the second would silently win.
    if (!seen.insert(k).second) r.fail(full, "given twice");
    const auto it = keys.find(k);
    if (it == keys.end()) {
      std::string known;
      for (const auto& [name, h] : keys) known += (known.empty() ? "" : ", ") + name;
      r.fail(full, "unknown key (known here: " + known + ")");
    }
    it->second(kv.second, full);
  }
}

void apply_set(YAML::Node root, const std::string& set, const std::string& file) {
  const std::size_t eq = set.find('=');
  if (eq == std::string::npos || eq == 0) throw ScenarioError(file + ": --set '" + set + "': expected key=value");
  const std::string key = set.substr(0, eq);
  YAML::Node value;
  try {
    value = YAML::Load(set.substr(eq + 1));
  } catch (const YAML::Exception& e) {
    throw ScenarioError(file + ": --set " + key + ": " + e.what());
  }
  std::vector<std::string> parts;
  for (std::size_t s = 0, d; s <= key.size(); s = d + 1) {
    d = key.find('.', s);
    if (d == std::string::npos) d = key.size();
    parts.push_back(key.substr(s, d - s));
  }
  for (const auto& p : parts)
    if (p.empty()) throw ScenarioError(file + ": --set " + key + ": expected key names joined by dots");
  std::vector<YAML::Node> chain{root};
  std::string prefix;
  for (std::size_t i = 0; i + 1 < parts.size(); ++i) {
    prefix += (i ? "." : "") + parts[i];
    YAML::Node child = chain.back()[parts[i]];
    if (!child.IsDefined() || child.IsNull()) {
      chain.back()[parts[i]] = YAML::Node(YAML::NodeType::Map);
      child = chain.back()[parts[i]];
    } else if (!child.IsMap()) {
      throw ScenarioError(file + ": --set " + key + ": '" + prefix + "' is " + describe(child) + ", not a section of keys");
    }
    chain.push_back(child);
  }
  chain.back()[parts.back()] = value;
}

std::string describe(const YAML::Node& n) {
  if (!n.IsDefined() || n.IsNull()) return "nothing";
  if (n.IsMap()) return "a map";
  if (n.IsSequence()) return "a list";
  return "'" + n.Scalar() + "'";
}


YAML::Node load_yaml(const std::string& path, const std::string& what) {
  try {
    return YAML::LoadFile(path);
  } catch (const YAML::BadFile&) {
    throw ScenarioError(path + ": cannot open the " + what);
  } catch (const YAML::Exception& e) {
    throw ScenarioError(path + ": not valid YAML: " + e.what());
  }
}

}  // namespace ijpf::scenarios
