#include "ampc/studies/sweeps/yaml_key_path_internal.h"

#include <limits>
#include <set>
#include <sstream>

#include "ampc/common/input_error.h"
#include "ampc/common/limits.h"
#include "ampc/common/number_text.h"
#include "ampc/studies/report/claims.h"

namespace ampc::sweep_internal {

std::vector<std::string> SplitKey(const std::string& key) {
  std::vector<std::string> parts;
  std::stringstream ss(key);
  for (std::string p; std::getline(ss, p, '.');) parts.push_back(p);
  return parts;
}

std::optional<std::size_t> IndexOf(const std::string& segment) {
  if (segment.empty() || segment.size() > 6 ||
      segment.find_first_not_of("0123456789") != std::string::npos) {
    return std::nullopt;
  }
  return static_cast<std::size_t>(std::stoul(segment));
}

bool SetAt(YAML::Node root, const std::string& key, const YAML::Node& value,
           MissingKeys missing) {
  const bool add = missing == MissingKeys::kAdd;
  const std::vector<std::string> parts = SplitKey(key);
  if (parts.empty()) return false;
  YAML::Node node = root;
  for (std::size_t i = 0; i < parts.size(); ++i) {
    const bool last = i + 1 == parts.size();
    if (node.IsMap() || (add && node.IsNull())) {
      if (!add && !node[parts[i]]) return false;
      if (last) {
        node[parts[i]] = value;
        return true;
      }
      // The study's parser judges the keys that kAdd adds.
      if (!node[parts[i]]) node[parts[i]] = YAML::Node(YAML::NodeType::Map);
      node.reset(node[parts[i]]);
    } else if (node.IsSequence()) {
      const std::optional<std::size_t> k = IndexOf(parts[i]);
      if (!k || *k >= node.size()) return false;
      if (last) {
        node[*k] = value;
        return true;
      }
      node.reset(node[*k]);
    } else {
      return false;
    }
  }
  return false;
}

std::string FlowText(const YAML::Node& node) {
  if (node.IsScalar()) return node.Scalar();
  YAML::Emitter out;
  out << YAML::Flow << node;
  return out.c_str();
}

std::vector<std::pair<std::string, std::string>> CellValues(
    const std::vector<SweepAxis>& grid, std::size_t cell) {
  std::vector<std::pair<std::string, std::string>> values(grid.size());
  for (std::size_t a = grid.size(); a-- > 0;) {
    const SweepAxis& axis = grid[a];
    values[a] = {axis.key, axis.values[cell % axis.values.size()]};
    cell /= axis.values.size();
  }
  return values;
}

std::vector<std::string> AxisValues(const YAML::Node& values, const std::string& file,
                                    const std::string& field) {
  if (!values.IsSequence() || values.size() == 0) {
    throw InputError(file, field, "expected a non-empty list of values");
  }
  std::vector<std::string> texts;
  std::set<std::string> seen;
  for (std::size_t i = 0; i < values.size(); ++i) {
    texts.push_back(FlowText(values[i]));
    if (!seen.insert(texts.back()).second) {
      throw InputError(file, field, "value " + texts.back() + " is listed twice");
    }
  }
  return texts;
}

std::size_t SweepCells(const std::vector<SweepAxis>& grid) {
  std::size_t n = 1;
  for (const SweepAxis& a : grid) {
    const std::size_t k = a.values.size();
    if (k != 0 && n > std::numeric_limits<std::size_t>::max() / k) {
      return std::numeric_limits<std::size_t>::max();
    }
    n *= k;
  }
  return n;
}

void CheckSweepRuns(std::size_t cells, std::size_t draws, std::size_t controllers,
                    const std::string& file) {
  const double runs = static_cast<double>(cells) * static_cast<double>(draws) *
                      static_cast<double>(controllers);
  if (runs > kMaxSweepRuns) {
    throw InputError(file, "grid",
                     "is " + RoundTripText(runs) +
                         " runs (cells × draws × controllers): " + "at most " +
                         RoundTripText(kMaxSweepRuns) + " (the sweep limit)");
  }
}

std::vector<SweepAxis> ParseGrid(const YAML::Node& node, const std::string& file,
                                 const YAML::Node& full, MissingKeys missing,
                                 const std::string& no_such_key) {
  if (!node.IsMap() || node.size() == 0) {
    throw InputError(file, "grid", "expected a mapping of key paths to lists of values");
  }
  std::vector<SweepAxis> grid;
  for (const auto& kv : node) {
    SweepAxis axis;
    axis.key = kv.first.as<std::string>();
    const std::string field = "grid." + axis.key;
    for (const SweepAxis& other : grid) {  // one column per key in results.csv
      if (other.key == axis.key) throw InputError(file, field, "key given twice");
    }
    if (axis.key.rfind("controllers", 0) == 0) {
      throw InputError(file, field,
                       "the controllers are the rows of a sweep, not an axis");
    }
    YAML::Node probe = YAML::Clone(full);
    if (!SetAt(probe, axis.key, YAML::Node(0), missing)) {
      throw InputError(file, field, no_such_key);
    }
    axis.values = AxisValues(kv.second, file, field);
    grid.push_back(std::move(axis));
  }
  return grid;
}

nlohmann::ordered_json ValueJson(const std::string& text) {
  if (const std::optional<double> v = ParseFiniteNumber(text)) return *v;
  return text;
}

nlohmann::ordered_json GridJson(const std::vector<SweepAxis>& grid) {
  nlohmann::ordered_json json = nlohmann::ordered_json::array();
  for (const SweepAxis& a : grid) {
    nlohmann::ordered_json values = nlohmann::ordered_json::array();
    for (const std::string& v : a.values) values.push_back(ValueJson(v));
    json.push_back({{"key", a.key}, {"values", values}});
  }
  return json;
}

nlohmann::ordered_json CellValuesJson(const std::vector<SweepAxis>& grid,
                                      std::size_t cell) {
  nlohmann::ordered_json values = nlohmann::ordered_json::object();
  for (const auto& [key, value] : CellValues(grid, cell)) values[key] = ValueJson(value);
  return values;
}

nlohmann::ordered_json MetricStatsJson(
    const std::map<std::string, std::vector<double>>& metrics,
    const std::vector<std::string>& names) {
  nlohmann::ordered_json m = nlohmann::ordered_json::object();
  for (const std::string& name : names) {
    const auto it = metrics.find(name);
    if (it == metrics.end() || it->second.empty()) {
      m[name] = nullptr;
      continue;
    }
    const SampleStats s = ComputeStats(it->second);
    m[name] = {{"n", s.n},
               {"mean", s.mean},
               {"std", s.std},
               {"ci_low", s.ci_low},
               {"ci_high", s.ci_high}};
  }
  return m;
}

}  // namespace ampc::sweep_internal
