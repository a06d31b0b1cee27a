// The row `pid`: decentralized PID, one loop per named output–input pair, each adding
// to the input's equilibrium value, saturated at the plant's input limits.

#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "ampc/common/input_error.h"
#include "ampc/core/loops/pid.h"
#include "ampc/studies/controllers/builtin_controllers_internal.h"
#include "ampc/studies/controllers/generic_design.h"

namespace ampc {

namespace {

struct PidPair {
  int output = 0;
  int input = 0;
};

class GenericPid final : public SystemController {
 public:
  GenericPid(std::vector<PidPair> pairs, std::vector<PidController> loops,
             Eigen::VectorXd u_eq, Eigen::VectorXd u_min, Eigen::VectorXd u_max)
      : pairs_(std::move(pairs)),
        loops_(std::move(loops)),
        u_eq_(std::move(u_eq)),
        u_min_(std::move(u_min)),
        u_max_(std::move(u_max)) {
    Reset();
  }

  std::string_view name() const override { return "pid"; }

  const SystemControlOutput& Step(double /*t*/, const Eigen::VectorXd& y,
                                  const Eigen::VectorXd& r,
                                  const Eigen::VectorXd& /*scheduling*/) override {
    out_.u = u_eq_;
    for (std::size_t i = 0; i < pairs_.size(); ++i) {
      out_.u(pairs_[i].input) += loops_[i].Step(r(pairs_[i].output), y(pairs_[i].output));
    }
    out_.u = generic::Saturate(out_.u, u_min_, u_max_);
    return out_;
  }

  void Reset() override {
    for (PidController& p : loops_) p.Reset();
    out_ = SystemControlOutput{};
    out_.u = u_eq_;
  }

 private:
  std::vector<PidPair> pairs_;
  std::vector<PidController> loops_;
  Eigen::VectorXd u_eq_, u_min_, u_max_;
  SystemControlOutput out_;
};

// "OUTPUT:INPUT, …", or empty for output i → input i (i < min(ny, nu)).
std::vector<PidPair> ParsePairs(const std::string& text, const Plant& plant) {
  std::vector<PidPair> pairs;
  if (text.empty()) {
    for (int i = 0; i < std::min(plant.ny(), plant.nu()); ++i) pairs.push_back({i, i});
    return pairs;
  }
  const std::vector<std::string> outputs = generic::OutputNames(plant);
  std::vector<std::string> inputs;
  for (const SignalSpec& s : plant.inputs()) inputs.push_back(s.name);
  for (const std::string& item : generic::SplitList(text)) {
    const auto colon = item.find(':');
    if (colon == std::string::npos) {
      throw InputError("", "pairs", "expected OUTPUT:INPUT, got '" + item + "'");
    }
    std::string out_name = item.substr(0, colon), in_name = item.substr(colon + 1);
    const auto trim = [](std::string s) {
      const auto b = s.find_first_not_of(" \t");
      const auto e = s.find_last_not_of(" \t");
      return b == std::string::npos ? std::string() : s.substr(b, e - b + 1);
    };
    out_name = trim(out_name);
    in_name = trim(in_name);
    const int o = generic::IndexOf(outputs, out_name);
    const int u = generic::IndexOf(inputs, in_name);
    if (o < 0) {
      throw InputError("", "pairs",
                       "plant " + plant.name() + " has no output '" + out_name + "'");
    }
    if (u < 0) {
      throw InputError("", "pairs",
                       "plant " + plant.name() + " has no input '" + in_name + "'");
    }
    for (const PidPair& p : pairs) {
      if (p.output == o) {
        throw InputError("", "pairs", "output '" + out_name + "' is paired twice");
      }
    }
    pairs.push_back({o, u});
  }
  if (pairs.empty()) throw InputError("", "pairs", "names no pair");
  return pairs;
}

}  // namespace

ControllerDefinition GenericPidController() {
  ControllerDefinition d;
  d.name = "pid";
  d.label = "PID";
  d.description =
      "decentralized PID on named output–input pairs around the equilibrium input (any "
      "plant)";
  auto& f = d.settings;
  f.push_back(TextSetting("pairs", "", {},
                          "loops as \"OUTPUT:INPUT, …\" (empty: output i drives input "
                          "i)")
                  .MayBeEmpty());
  f.push_back(NumbersSetting("kp", {1.0},
                             "proportional gain per pair (input unit per output unit; "
                             "negative for a plant whose gain is negative); one for all")
                  .AnyLength()
                  .Search(-20.0, 20.0));
  f.push_back(NumbersSetting("ki", {0.1}, "integral gain per pair, 1/s; one for all")
                  .AnyLength()
                  .Search(-10.0, 10.0));
  f.push_back(NumbersSetting("kd", {0.0}, "derivative gain per pair, s; one for all")
                  .AnyLength()
                  .Search(-5.0, 5.0));
  f.push_back(NumberSetting("derivative_filter", 0.05,
                            "time constant of the derivative filter, s")
                  .NonNegative());
  d.build_system = [](const ControllerSettings& s, const SystemContext& c) {
    const generic::LinearDesign design = generic::MakeLinearDesign(c);
    const std::vector<PidPair> pairs = ParsePairs(s.Text("pairs"), *c.plant);
    const int n = static_cast<int>(pairs.size());
    const Eigen::VectorXd kp = generic::Expand(s, "kp", n, "pair");
    const Eigen::VectorXd ki = generic::Expand(s, "ki", n, "pair");
    const Eigen::VectorXd kd = generic::Expand(s, "kd", n, "pair");
    std::vector<PidController> loops;
    for (int i = 0; i < n; ++i) {
      PidSettings p;
      p.kp = kp(i);
      p.ki = ki(i);
      p.kd = kd(i);
      p.derivative_filter_s = s.Number("derivative_filter");
      const int u = pairs[static_cast<std::size_t>(i)].input;
      p.output_min = design.u_min(u) - design.u_eq(u);
      p.output_max = design.u_max(u) - design.u_eq(u);
      p.ts = c.ts;
      loops.emplace_back(p);
    }
    return std::unique_ptr<SystemController>(std::make_unique<GenericPid>(
        pairs, std::move(loops), design.u_eq, design.u_min, design.u_max));
  };
  return d;
}

}  // namespace ampc
