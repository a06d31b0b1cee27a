#include "ampc/common/yaml_fields_internal.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <sstream>
#include <vector>

#include <yaml-cpp/eventhandler.h>

#include "ampc/common/closest_name.h"
#include "ampc/common/input_file.h"

namespace ampc::yaml {

namespace {

InputError NotYaml(const std::string& origin, const YAML::ParserException& e) {
  return InputError(
      origin, "",
      "is not valid YAML (line " + std::to_string(e.mark.line + 1) + ": " + e.msg + ")");
}

// What yaml-cpp's node API accepts silently, found on the parser's events (an alias is
// one event, never a copy, so an alias bomb costs nothing here): a key given twice in one
// mapping (the node keeps both pairs and a lookup finds the first, so the second value is
// never checked) and a second document (YAML::Load reads the first only).
class StructureCheck : public YAML::EventHandler {
 public:
  explicit StructureCheck(const std::string& origin) : origin_(origin) {}

  void OnDocumentStart(const YAML::Mark& mark) override {
    if (++documents_ > 1) {
      throw InputError(origin_, "",
                       "holds a second YAML document (line " +
                           std::to_string(mark.line + 1) + "): one document per file");
    }
  }
  void OnDocumentEnd() override {}
  void OnNull(const YAML::Mark& mark, YAML::anchor_t) override {
    static const std::string kNull = "~";
    Node(mark, &kNull);
  }
  void OnAlias(const YAML::Mark& mark, YAML::anchor_t) override { Node(mark, nullptr); }
  void OnScalar(const YAML::Mark& mark, const std::string&, YAML::anchor_t,
                const std::string& value) override {
    Node(mark, &value);
  }
  void OnSequenceStart(const YAML::Mark&, const std::string&, YAML::anchor_t,
                       YAML::EmitterStyle::value) override {
    Open(false);
  }
  void OnSequenceEnd() override { frames_.pop_back(); }
  void OnMapStart(const YAML::Mark&, const std::string&, YAML::anchor_t,
                  YAML::EmitterStyle::value) override {
    Open(true);
  }
  void OnMapEnd() override { frames_.pop_back(); }

 private:
  struct Frame {
    bool map = false;
    std::string path;                  // the field this collection is, "a.b[2]"
    std::size_t items = 0;             // nodes seen so far (keys and values in a map)
    std::string key;                   // a map's current key, once its value is due
    std::map<std::string, int> lines;  // a map's scalar keys, with their lines
  };

  // The field a node at the current position is.
  std::string Here() const {
    if (frames_.empty()) return "";
    const Frame& f = frames_.back();
    if (!f.map) return f.path + "[" + std::to_string(f.items) + "]";
    return f.path.empty() ? f.key : f.path + "." + f.key;
  }

  // A scalar (`value`), null ("~") or alias (nullptr) at the current position.
  void Node(const YAML::Mark& mark, const std::string* value) {
    if (frames_.empty()) return;
    Frame& f = frames_.back();
    if (f.map && f.items % 2 == 0) {
      f.key = value != nullptr ? *value : "*";
      if (value != nullptr) {
        const auto [at, fresh] = f.lines.emplace(*value, mark.line + 1);
        if (!fresh) {
          throw InputError(origin_, Here(),
                           "key given twice (lines " + std::to_string(at->second) +
                               " and " + std::to_string(mark.line + 1) + ")");
        }
      }
    }
    ++f.items;
  }

  void Open(bool map) {
    std::string path;
    if (!frames_.empty()) {
      Frame& f = frames_.back();
      if (f.map && f.items % 2 == 0) f.key = "?";  // a collection as a key
      path = Here();
      ++f.items;
    }
    Frame frame;
    frame.map = map;
    frame.path = std::move(path);
    frames_.push_back(std::move(frame));
  }

  const std::string& origin_;
  int documents_ = 0;
  std::vector<Frame> frames_;
};

// One document, no key twice in a mapping: InputError naming `origin` otherwise.
void CheckStructure(std::istream& in, const std::string& origin) {
  StructureCheck check(origin);
  YAML::Parser parser(in);
  while (parser.HandleNextDocument(check)) {
  }
}

}  // namespace

YAML::Node LoadFile(const std::string& path) {
  // A regular file under the size cap only: a FIFO or device is never waited on.
  return LoadText(ReadInputFile(path), path);
}

YAML::Node LoadText(const std::string& text, const std::string& origin) {
  try {
    YAML::Node node = YAML::Load(text);
    std::istringstream in(text);
    CheckStructure(in, origin);
    return node;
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
