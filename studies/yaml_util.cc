#include <algorithm>
#include <cmath>
#include <vector>

#include "ampc/studies/yaml_util_internal.h"

namespace ampc::yaml {

namespace {

InputError NotYaml(const std::string& origin, const YAML::ParserException& e) {
  return InputError(
      origin, "",
      "is not valid YAML (line " + std::to_string(e.mark.line + 1) + ": " + e.msg + ")");
}

}  // namespace

YAML::Node LoadFile(const std::string& path) {
  try {
    return YAML::LoadFile(path);
  } catch (const YAML::BadFile&) {
    throw InputError(path, "", "cannot be read");
  } catch (const YAML::ParserException& e) {
    throw NotYaml(path, e);
  }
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

namespace {

// Levenshtein distance, for suggesting the key a typo meant.
std::size_t EditDistance(const std::string& a, const std::string& b) {
  std::vector<std::size_t> row(b.size() + 1);
  for (std::size_t j = 0; j <= b.size(); ++j) row[j] = j;
  for (std::size_t i = 1; i <= a.size(); ++i) {
    std::size_t diagonal = row[0];
    row[0] = i;
    for (std::size_t j = 1; j <= b.size(); ++j) {
      const std::size_t up = row[j];
      row[j] = std::min({row[j] + 1, row[j - 1] + 1, diagonal + (a[i - 1] != b[j - 1])});
      diagonal = up;
    }
  }
  return row[b.size()];
}

}  // namespace

void RejectUnknownKeys(const YAML::Node& map, const std::vector<std::string>& known,
                       const std::string& file, const std::string& section) {
  if (!map.IsMap()) throw InputError(file, section, "expected a mapping");
  for (const auto& kv : map) {
    const std::string key = kv.first.as<std::string>();
    bool found = false;
    for (const std::string& k : known) found = found || k == key;
    if (!found) {
      std::string list, closest;
      std::size_t best = key.size() / 3 + 2;  // a suggestion only for a near miss
      for (const std::string& k : known) {
        list += (list.empty() ? "" : ", ") + k;
        const std::size_t d = EditDistance(key, k);
        if (d < best) {
          best = d;
          closest = k;
        }
      }
      throw InputError(file, section.empty() ? key : section + "." + key,
                       "unknown key" +
                           (closest.empty() ? "" : " (did you mean '" + closest + "'?)") +
                           " (known: " + list + ")");
    }
  }
}

}  // namespace ampc::yaml
