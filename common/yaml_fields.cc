#include "ampc/common/yaml_fields_internal.h"

#include <algorithm>
#include <cmath>
#include <vector>

#include "ampc/common/closest_name.h"
#include "ampc/common/input_file.h"

namespace ampc::yaml {

namespace {

InputError NotYaml(const std::string& origin, const YAML::ParserException& e) {
  return InputError(
      origin, "",
      "is not valid YAML (line " + std::to_string(e.mark.line + 1) + ": " + e.msg + ")");
}

}  // namespace

YAML::Node LoadFile(const std::string& path) {
  // A regular file under the size cap only: a FIFO or device is never waited on.
  return LoadText(ReadInputFile(path), path);
}

YAML::Node LoadText(const std::string& text, const std::string& origin) {
  try {
    return YAML::Load(text);
  } catch (const YAML::ParserException& e) {
    throw NotYaml(origin, e);
  }
}

double Number(const YAML::Node& node, const std::string& file, const std::string& field) {
  const double v = As<double>(node, file, field, "a number");
  if (!std::isfinite(v)) throw InputError(file, field, "expected a finite number");
  return v;
}

std::vector<double> Numbers(const YAML::Node& node, const std::string& file,
                            const std::string& field) {
  if (!node.IsSequence()) throw InputError(file, field, "expected a list of numbers");
  std::vector<double> out;
  for (std::size_t i = 0; i < node.size(); ++i) {
    out.push_back(Number(node[i], file, field + "[" + std::to_string(i) + "]"));
  }
  return out;
}

std::string Text(const YAML::Node& node, const std::string& file,
                 const std::string& field) {
  if (!node.IsScalar()) throw InputError(file, field, "expected a string");
  return node.as<std::string>();
}

YAML::Node Required(const YAML::Node& parent, const std::string& key,
                    const std::string& file, const std::string& field) {
  const YAML::Node n = parent[key];
  if (!n) throw InputError(file, field, "missing");
  return n;
}

std::vector<std::pair<double, double>> Pairs(const YAML::Node& node,
                                             const std::string& file,
                                             const std::string& field) {
  if (!node.IsSequence())
    throw InputError(file, field, "expected a list of [a, b] pairs");
  std::vector<std::pair<double, double>> out;
  for (std::size_t i = 0; i < node.size(); ++i) {
    const std::string item = field + "[" + std::to_string(i) + "]";
    if (!node[i].IsSequence() || node[i].size() != 2) {
      throw InputError(file, item, "expected a pair [a, b]");
    }
    out.emplace_back(Number(node[i][0], file, item), Number(node[i][1], file, item));
  }
  return out;
}

void RejectUnknownKeys(const YAML::Node& map, const std::vector<std::string>& known,
                       const std::string& file, const std::string& section) {
  if (!map.IsMap()) throw InputError(file, section, "expected a mapping");
  for (const auto& kv : map) {
    if (!kv.first.IsScalar()) {
      throw InputError(file, section, "a key is a list or a mapping, not a name");
    }
    const std::string key = kv.first.as<std::string>();
    bool found = false;
    for (const std::string& k : known) found = found || k == key;
    if (!found) {
      std::string list;
      for (const std::string& k : known) list += (list.empty() ? "" : ", ") + k;
      const std::string closest = ClosestName(key, known);
      throw InputError(file, section.empty() ? key : section + "." + key,
                       "unknown key" +
                           (closest.empty() ? "" : " (did you mean '" + closest + "'?)") +
                           " (known: " + list + ")");
    }
  }
}

std::vector<std::uint64_t> SeedList(const YAML::Node& node, const std::string& file,
                                    const std::string& field) {
  if (!node.IsSequence() || node.size() == 0) {
    throw InputError(file, field, "expected a non-empty list of noise seeds");
  }
  std::vector<std::uint64_t> seeds;
  for (std::size_t i = 0; i < node.size(); ++i) {
    const auto seed = As<std::uint64_t>(node[i], file, field, "non-negative integers");
    if (std::find(seeds.begin(), seeds.end(), seed) != seeds.end()) {
      throw InputError(file, field, "seed " + std::to_string(seed) + " is repeated");
    }
    seeds.push_back(seed);
  }
  return seeds;
}

}  // namespace ampc::yaml
