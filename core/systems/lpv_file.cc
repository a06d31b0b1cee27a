#include "ampc/core/systems/lpv_file.h"

#include <cmath>
#include <cstdio>
#include <fstream>
#include <sstream>
#include <stdexcept>

#include <yaml-cpp/yaml.h>

#include "ampc/common/input_error.h"
#include "ampc/common/input_file.h"
#include "ampc/common/interrupt.h"
#include "ampc/common/limits.h"
#include "ampc/common/number_text.h"
#include "ampc/common/yaml_fields_internal.h"
#include "ampc/core/systems/discretize.h"

namespace ampc {
namespace {

std::string Quoted(const std::string& s) {
  std::string out = "\"";
  for (char c : s) {
    if (c == '"' || c == '\\') out += '\\';
    out += c;
  }
  return out + "\"";
}

std::string Row(const Eigen::Ref<const Eigen::VectorXd>& v) {
  std::string s = "[";
  for (Eigen::Index i = 0; i < v.size(); ++i) s += (i ? ", " : "") + RoundTripText(v(i));
  return s + "]";
}

std::string Matrix(const Eigen::MatrixXd& m) {
  std::string s = "[";
  for (Eigen::Index r = 0; r < m.rows(); ++r) {
    s += (r ? ", " : "") + Row(m.row(r).transpose());
  }
  return s + "]";
}

std::string Names(const std::vector<std::string>& names) {
  std::string s = "[";
  for (size_t i = 0; i < names.size(); ++i) s += (i ? ", " : "") + Quoted(names[i]);
  return s + "]";
}

void WriteModel(std::ostream& out, const char* key, const StateSpace& m) {
  out << "    " << key << ":\n"
      << "      A: " << Matrix(m.A) << "\n"
      << "      B: " << Matrix(m.B) << "\n"
      << "      C: " << Matrix(m.C) << "\n"
      << "      D: " << Matrix(m.D) << "\n";
}

// Reading, with the field path in every error.
class Reader {
 public:
  explicit Reader(std::string source) : source_(std::move(source)) {}

  [[noreturn]] void Fail(const std::string& field, const std::string& problem) const {
    throw InputError(source_, field, problem);
  }

  YAML::Node Required(const YAML::Node& parent, const std::string& key,
                      const std::string& field) const {
    return yaml::Required(parent, key, source_, field);
  }

  double Double(const YAML::Node& n, const std::string& field) const {
    return yaml::Number(n, source_, field);
  }

  std::string String(const YAML::Node& n, const std::string& field) const {
    return yaml::Text(n, source_, field);
  }

  std::vector<std::string> Strings(const YAML::Node& n, const std::string& field) const {
    if (!n) return {};
    if (!n.IsSequence()) Fail(field, "must be a list of names");
    std::vector<std::string> v;
    for (size_t i = 0; i < n.size(); ++i) {
      v.push_back(String(n[i], field + "[" + std::to_string(i) + "]"));
    }
    return v;
  }

  Eigen::VectorXd Vector(const YAML::Node& n, const std::string& field) const {
    if (!n) return {};
    const std::vector<double> v = yaml::Numbers(n, source_, field);
    return Eigen::Map<const Eigen::VectorXd>(v.data(),
                                             static_cast<Eigen::Index>(v.size()));
  }

  // Refuses a matrix dimension above kMaxLpvDimension before anything is allocated.
  void CheckDimension(const std::string& field, const char* what, size_t count) const {
    if (count > kMaxLpvDimension) {
      Fail(field, "has " + std::to_string(count) + " " + what + ": at most " +
                      std::to_string(kMaxLpvDimension) + " (the LPV size limit)");
    }
  }

  Eigen::MatrixXd Matrix(const YAML::Node& n, const std::string& field) const {
    if (!n.IsSequence()) Fail(field, "must be a list of rows");
    const size_t rows = n.size();
    CheckDimension(field, "rows", rows);
    size_t cols = 0;
    for (size_t r = 0; r < rows; ++r) {
      const std::string f = field + "[" + std::to_string(r) + "]";
      if (!n[r].IsSequence()) Fail(f, "must be a row (a list of numbers)");
      if (r == 0) {
        cols = n[r].size();
        CheckDimension(field, "columns", cols);
      }
      if (n[r].size() != cols) {
        Fail(f, "has " + std::to_string(n[r].size()) + " entries, row 0 has " +
                    std::to_string(cols));
      }
    }
    Eigen::MatrixXd m(rows, cols);
    for (size_t r = 0; r < rows; ++r) {
      for (size_t c = 0; c < cols; ++c) {
        m(static_cast<Eigen::Index>(r), static_cast<Eigen::Index>(c)) = Double(
            n[r][c], field + "[" + std::to_string(r) + "][" + std::to_string(c) + "]");
      }
    }
    return m;
  }

  StateSpace Model(const YAML::Node& n, const std::string& field, double ts) const {
    if (!n.IsMap()) Fail(field, "must be a map with A, B, C, D");
    StateSpace m;
    m.A = Matrix(Required(n, "A", field + ".A"), field + ".A");
    m.B = Matrix(Required(n, "B", field + ".B"), field + ".B");
    m.C = Matrix(Required(n, "C", field + ".C"), field + ".C");
    m.D = Matrix(Required(n, "D", field + ".D"), field + ".D");
    m.ts = ts;
    // An empty matrix reads as 0 × 0: give it the size its neighbours imply.
    if (m.B.size() == 0) m.B.resize(m.A.rows(), 0);
    if (m.D.size() == 0) m.D.resize(m.C.rows(), m.B.cols());
    try {
      m.Validate();
    } catch (const std::invalid_argument& e) {
      Fail(field, e.what());
    }
    return m;
  }

 private:
  std::string source_;
};

}  // namespace

void LpvFile::Validate() const {
  const auto fail = [](const std::string& field, const std::string& problem) {
    throw std::invalid_argument(field + ": " + problem);
  };
  if (parameter.empty()) fail("parameter", "must not be empty");
  if (!(std::isfinite(ts) && ts > 0.0)) fail("ts", "must be > 0");
  if (points.empty()) fail("points", "must have at least one grid point");
  for (size_t i = 0; i < points.size(); ++i) {
    const std::string f = "points[" + std::to_string(i) + "]";
    if (!points[i].continuous && !points[i].discrete) {
      fail(f, "has neither a continuous nor a discrete model");
    }
  }
  const StateSpace& first = points.front().any();
  const std::string first_name =
      std::string("points[0].") + (points.front().discrete ? "discrete" : "continuous");
  for (size_t i = 0; i < points.size(); ++i) {
    const LpvFilePoint& p = points[i];
    const std::string f = "points[" + std::to_string(i) + "]";
    if (!std::isfinite(p.rho)) fail(f + ".rho", "must be finite");
    if (i > 0 && !(p.rho > points[i - 1].rho))
      fail(f + ".rho", "grid must be strictly increasing");
    for (const std::optional<StateSpace>* m : {&p.continuous, &p.discrete}) {
      if (!*m) continue;
      const std::string g = f + (m == &p.continuous ? ".continuous" : ".discrete");
      try {
        (*m)->Validate();
      } catch (const std::invalid_argument& e) {
        fail(g, e.what());
      }
      if ((*m)->nx() != first.nx() || (*m)->nu() != first.nu() ||
          (*m)->ny() != first.ny()) {
        fail(g, "sizes differ from " + first_name);
      }
    }
    if (p.continuous && p.continuous->ts != 0.0)
      fail(f + ".continuous", "must be continuous (ts = 0)");
    if (p.discrete && std::abs(p.discrete->ts - ts) > 1e-12 * ts)
      fail(f + ".discrete", "ts differs from the file's ts");
    if (p.x_op.size() != 0 && p.x_op.size() != first.nx())
      fail(f + ".x_op", "must have nx entries");
    if (p.u_op.size() != 0 && p.u_op.size() != first.nu())
      fail(f + ".u_op", "must have nu entries");
    if (p.innovation_gain.size() != 0 && (p.innovation_gain.rows() != first.nx() ||
                                          p.innovation_gain.cols() != first.ny()))
      fail(f + ".innovation_gain", "must be nx × ny");
    for (const auto& [name, value] : p.fit) {
      if (name.empty()) fail(f + ".fit", "a figure has an empty name");
      if (std::isnan(value)) fail(f + ".fit." + name, "must be a number (not NaN)");
    }
  }
  if (!states.empty() && static_cast<int>(states.size()) != first.nx())
    fail("states", "must have nx names");
  if (!inputs.empty() && static_cast<int>(inputs.size()) != first.nu())
    fail("inputs", "must have nu names");
  if (!outputs.empty() && static_cast<int>(outputs.size()) != first.ny())
    fail("outputs", "must have ny names");
}

bool LpvFile::HasContinuous() const {
  if (points.empty()) return false;
  for (const LpvFilePoint& p : points)
    if (!p.continuous) return false;
  return true;
}

bool LpvFile::HasDiscrete() const {
  if (points.empty()) return false;
  for (const LpvFilePoint& p : points)
    if (!p.discrete) return false;
  return true;
}

LpvModel LpvFile::Discrete() const {
  std::vector<LpvPoint> pts;
  for (const LpvFilePoint& p : points) {
    pts.push_back({p.rho, p.discrete ? *p.discrete : DiscretizeZoh(*p.continuous, ts),
                   p.x_op, p.u_op});
  }
  return LpvModel(parameter, std::move(pts));
}

LpvModel LpvFile::Continuous() const {
  std::vector<LpvPoint> pts;
  for (size_t i = 0; i < points.size(); ++i) {
    const LpvFilePoint& p = points[i];
    if (!p.continuous) {
      throw std::invalid_argument("points[" + std::to_string(i) +
                                  "]: has no continuous model");
    }
    pts.push_back({p.rho, *p.continuous, p.x_op, p.u_op});
  }
  return LpvModel(parameter, std::move(pts));
}

std::string LpvFileToYaml(const LpvFile& file) {
  file.Validate();
  std::ostringstream out;
  out << "# LPV model file (ampc, docs/file-formats.md): local linear models on a "
         "grid of "
      << file.parameter << ".\n";
  out << "format: ampc-lpv-model\nversion: " << kLpvFileVersion << "\n";
  out << "parameter: " << Quoted(file.parameter) << "\n";
  std::string grid = "[";
  for (size_t i = 0; i < file.points.size(); ++i)
    grid += (i ? ", " : "") + RoundTripText(file.points[i].rho);
  out << "grid: " << grid << "]\n";
  out << "ts: " << RoundTripText(file.ts) << "\n";
  if (!file.source.empty()) out << "source: " << Quoted(file.source) << "\n";
  if (!file.states.empty()) out << "states: " << Names(file.states) << "\n";
  if (!file.inputs.empty()) out << "inputs: " << Names(file.inputs) << "\n";
  if (!file.outputs.empty()) out << "outputs: " << Names(file.outputs) << "\n";
  out << "points:\n";
  for (const LpvFilePoint& p : file.points) {
    out << "  - rho: " << RoundTripText(p.rho) << "\n";
    out << "    x_op: " << Row(p.x_op) << "\n";
    out << "    u_op: " << Row(p.u_op) << "\n";
    if (p.continuous) WriteModel(out, "continuous", *p.continuous);
    if (p.discrete) WriteModel(out, "discrete", *p.discrete);
    if (p.innovation_gain.size() != 0)
      out << "    innovation_gain: " << Matrix(p.innovation_gain) << "\n";
    if (!p.note.empty()) out << "    note: " << Quoted(p.note) << "\n";
    if (!p.fit.empty()) {
      out << "    fit:\n";
      for (const auto& [name, value] : p.fit)
        out << "      " << Quoted(name) << ": " << RoundTripText(value) << "\n";
    }
  }
  return out.str();
}

void WriteLpvFile(std::ostream& out, const LpvFile& file) { out << LpvFileToYaml(file); }

namespace {

// Refuses more grid points than kMaxLpvPoints before any is read.
void CheckPointCount(const Reader& rd, size_t count) {
  if (count > kMaxLpvPoints) {
    rd.Fail("points", "has " + std::to_string(count) + " grid points: at most " +
                          std::to_string(kMaxLpvPoints) + " (the LPV size limit)");
  }
}

// Validate() as an InputError of `rd`'s file.
void ValidateRead(const Reader& rd, const LpvFile& f) {
  try {
    f.Validate();
  } catch (const std::invalid_argument& e) {
    const std::string what = e.what();
    const size_t colon = what.find(": ");
    if (colon == std::string::npos) rd.Fail("", what);
    rd.Fail(what.substr(0, colon), what.substr(colon + 2));
  }
}

// The file `ampc identify` wrote before the common format: `scheduling: {name, unit,
// column, grid}`, `ts`, `inputs`, `outputs`, `structure`, and per point `discrete`,
// `continuous` (a model or null), `operating_point: {x, u}` and a nested `fit`.
LpvFile ParseLegacyIdentifyFile(const YAML::Node& root, const Reader& rd) {
  LpvFile f;
  const YAML::Node sched = root["scheduling"];
  if (!sched.IsMap()) rd.Fail("scheduling", "must be a map (an old identify file)");
  f.parameter =
      rd.String(rd.Required(sched, "name", "scheduling.name"), "scheduling.name");
  f.ts = rd.Double(rd.Required(root, "ts", "ts"), "ts");
  if (!(std::isfinite(f.ts) && f.ts > 0.0)) rd.Fail("ts", "must be > 0");
  f.source = "ampc identify (file of the format before version 2)";
  if (root["log"]) f.source += " from " + rd.String(root["log"], "log");
  if (const YAML::Node st = root["structure"]; st && st.IsMap()) {
    if (st["kind"]) f.source += ", " + rd.String(st["kind"], "structure.kind");
    if (st["order"]) f.source += " order " + rd.String(st["order"], "structure.order");
  }
  f.inputs = rd.Strings(root["inputs"], "inputs");
  f.outputs = rd.Strings(root["outputs"], "outputs");
  const YAML::Node points = rd.Required(root, "points", "points");
  if (!points.IsSequence()) rd.Fail("points", "must be a list of grid points");
  CheckPointCount(rd, points.size());
  for (size_t i = 0; i < points.size(); ++i) {
    ThrowIfInterrupted();  // a large file stops promptly
    const std::string field = "points[" + std::to_string(i) + "]";
    const YAML::Node n = points[i];
    if (!n.IsMap()) rd.Fail(field, "must be a map");
    LpvFilePoint p;
    p.rho = rd.Double(rd.Required(n, "rho", field + ".rho"), field + ".rho");
    p.discrete = rd.Model(rd.Required(n, "discrete", field + ".discrete"),
                          field + ".discrete", f.ts);
    if (const YAML::Node c = n["continuous"]; c && !c.IsNull()) {
      p.continuous = rd.Model(c, field + ".continuous", 0.0);
    } else if (n["continuous_unavailable"]) {
      p.note = "no continuous model: " +
               rd.String(n["continuous_unavailable"], field + ".continuous_unavailable");
    }
    if (const YAML::Node op = n["operating_point"]; op && op.IsMap()) {
      p.x_op = rd.Vector(op["x"], field + ".operating_point.x");
      p.u_op = rd.Vector(op["u"], field + ".operating_point.u");
    }
    if (const YAML::Node fit = n["fit"]; fit && fit.IsMap()) {
      const std::string ff = field + ".fit";
      if (fit["identified"] && !fit["identified"].as<bool>(false)) {
        p.note += std::string(p.note.empty() ? "" : "; ") +
                  "interpolated linearly in rho between identified points";
      }
      for (const char* key : {"segments", "samples", "parameters"}) {
        if (fit[key]) p.fit[key] = rd.Double(fit[key], ff + "." + key);
      }
      if (fit["K"]) p.innovation_gain = rd.Matrix(fit["K"], ff + ".K");
      if (const YAML::Node outs = fit["outputs"]; outs && outs.IsSequence()) {
        for (size_t o = 0; o < outs.size(); ++o) {
          const std::string fo = ff + ".outputs[" + std::to_string(o) + "]";
          const std::string name = outs[o]["name"]
                                       ? rd.String(outs[o]["name"], fo + ".name")
                                       : "y" + std::to_string(o);
          for (const char* key : {"fit_percent", "residual_rms"}) {
            if (outs[o][key]) {
              p.fit[name + "." + key] = rd.Double(outs[o][key], fo + "." + key);
            }
          }
        }
      }
    }
    f.points.push_back(std::move(p));
  }
  ValidateRead(rd, f);
  return f;
}

}  // namespace

LpvFile ParseLpvFile(const std::string& yaml_text, const std::string& source) {
  const Reader rd(source);
  const YAML::Node root = yaml::LoadText(yaml_text, source);
  if (!root.IsMap()) rd.Fail("", "must be a YAML map (an LPV model file)");
  if (root["format"] && rd.String(root["format"], "format") != "ampc-lpv-model") {
    rd.Fail("format", "must be ampc-lpv-model");
  }
  if (!root["format"] && !root["parameter"] && root["scheduling"]) {
    return ParseLegacyIdentifyFile(root, rd);
  }
  int version = 1;
  if (root["version"]) {
    const double v = rd.Double(root["version"], "version");
    if (!(v == 1.0 || v == 2.0)) {
      rd.Fail("version", "this toolkit reads versions 1 and " +
                             std::to_string(kLpvFileVersion) +
                             " of the format, the file "
                             "is version " +
                             rd.String(root["version"], "version"));
    }
    version = static_cast<int>(v);
  }
  LpvFile f;
  f.parameter = rd.String(rd.Required(root, "parameter", "parameter"), "parameter");
  f.ts = rd.Double(rd.Required(root, "ts", "ts"), "ts");
  if (!(std::isfinite(f.ts) && f.ts > 0.0)) rd.Fail("ts", "must be > 0");
  if (root["source"]) f.source = rd.String(root["source"], "source");
  f.states = rd.Strings(root["states"], "states");
  f.inputs = rd.Strings(root["inputs"], "inputs");
  f.outputs = rd.Strings(root["outputs"], "outputs");
  const YAML::Node points = rd.Required(root, "points", "points");
  if (!points.IsSequence()) rd.Fail("points", "must be a list of grid points");
  CheckPointCount(rd, points.size());
  for (size_t i = 0; i < points.size(); ++i) {
    ThrowIfInterrupted();  // a large file stops promptly
    const std::string field = "points[" + std::to_string(i) + "]";
    const YAML::Node n = points[i];
    if (!n.IsMap()) rd.Fail(field, "must be a map");
    LpvFilePoint p;
    p.rho = rd.Double(rd.Required(n, "rho", field + ".rho"), field + ".rho");
    p.x_op = rd.Vector(n["x_op"], field + ".x_op");
    p.u_op = rd.Vector(n["u_op"], field + ".u_op");
    if (version == 1 || n["continuous"]) {
      p.continuous = rd.Model(rd.Required(n, "continuous", field + ".continuous"),
                              field + ".continuous", 0.0);
    }
    if (version == 1 || n["discrete"]) {
      p.discrete = rd.Model(rd.Required(n, "discrete", field + ".discrete"),
                            field + ".discrete", f.ts);
    }
    if (n["innovation_gain"]) {
      p.innovation_gain = rd.Matrix(n["innovation_gain"], field + ".innovation_gain");
    }
    if (n["note"]) p.note = rd.String(n["note"], field + ".note");
    if (const YAML::Node fit = n["fit"]) {
      if (!fit.IsMap()) rd.Fail(field + ".fit", "must be a map of name: number");
      for (const auto& kv : fit) {
        if (!kv.first.IsScalar())
          rd.Fail(field + ".fit", "must be a map of name: number");
        const std::string name = kv.first.as<std::string>();
        p.fit[name] = rd.Double(kv.second, field + ".fit." + name);
      }
    }
    f.points.push_back(std::move(p));
  }
  ValidateRead(rd, f);
  if (const YAML::Node grid = root["grid"]) {
    const Eigen::VectorXd g = rd.Vector(grid, "grid");
    if (g.size() != static_cast<Eigen::Index>(f.points.size())) {
      rd.Fail("grid", "has " + std::to_string(g.size()) + " values but there are " +
                          std::to_string(f.points.size()) + " points");
    }
    for (Eigen::Index i = 0; i < g.size(); ++i) {
      if (g(i) != f.points[static_cast<size_t>(i)].rho) {
        rd.Fail("grid", "value " + std::to_string(i) + " differs from points[" +
                            std::to_string(i) + "].rho");
      }
    }
  }
  return f;
}

LpvFile ReadLpvFile(const std::string& path) {
  return ParseLpvFile(ReadInputFile(path), path);
}

}  // namespace ampc
