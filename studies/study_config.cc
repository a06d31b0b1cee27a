#include "ampc/studies/study_config.h"

#include <fstream>
#include <sstream>

#include "ampc/studies/yaml_util_internal.h"

namespace ampc {

namespace {

using yaml::Number;

void ParseScenario(const YAML::Node& node, const std::string& file, Scenario* s) {
  yaml::RejectUnknownKeys(node,
                          {"duration", "ts", "plant", "initial_deg", "reference",
                           "payload", "noise", "torque_limit"},
                          file, "scenario");
  if (node["duration"]) s->duration = Number(node["duration"], file, "scenario.duration");
  if (node["ts"]) s->ts = Number(node["ts"], file, "scenario.ts");
  if (node["plant"]) {
    s->plant =
        yaml::As<std::string>(node["plant"], file, "scenario.plant", "full or rigid");
  }
  if (node["initial_deg"]) {
    const YAML::Node& a = node["initial_deg"];
    if (!a.IsSequence() || a.size() != 4) {
      throw InputError(file, "scenario.initial_deg",
                       "expected 4 angles [θ0, θ1, θ2, θ3]");
    }
    for (std::size_t i = 0; i < 4; ++i) {
      s->initial_deg[i] = Number(a[i], file, "scenario.initial_deg");
    }
  }
  if (node["reference"]) {
    s->reference.points = yaml::Pairs(node["reference"], file, "scenario.reference");
  }
  if (node["payload"]) {
    s->payload.points = yaml::Pairs(node["payload"], file, "scenario.payload");
  }
  if (node["noise"]) {
    const YAML::Node& n = node["noise"];
    yaml::RejectUnknownKeys(n, {"seed", "sigma_x", "sigma_theta"}, file,
                            "scenario.noise");
    if (n["seed"]) {
      s->noise.seed = yaml::As<std::uint64_t>(n["seed"], file, "scenario.noise.seed",
                                              "a non-negative integer");
    }
    if (n["sigma_x"])
      s->noise.sigma_x = Number(n["sigma_x"], file, "scenario.noise.sigma_x");
    if (n["sigma_theta"]) {
      s->noise.sigma_theta = Number(n["sigma_theta"], file, "scenario.noise.sigma_theta");
    }
  }
  if (node["torque_limit"]) {
    s->torque_limit = Number(node["torque_limit"], file, "scenario.torque_limit");
  }
  try {
    s->Validate();
  } catch (const std::invalid_argument& e) {
    throw InputError(file, "scenario", e.what());
  }
}

void ParsePid(const YAML::Node& node, const std::string& file, const std::string& section,
              PidSettings* pid) {
  yaml::RejectUnknownKeys(node,
                          {"kp", "ki", "kd", "derivative_filter_s", "anti_windup_gain",
                           "derivative_on_measurement"},
                          file, section);
  if (node["kp"]) pid->kp = Number(node["kp"], file, section + ".kp");
  if (node["ki"]) pid->ki = Number(node["ki"], file, section + ".ki");
  if (node["kd"]) pid->kd = Number(node["kd"], file, section + ".kd");
  if (node["derivative_filter_s"]) {
    pid->derivative_filter_s =
        Number(node["derivative_filter_s"], file, section + ".derivative_filter_s");
  }
  if (node["anti_windup_gain"]) {
    pid->anti_windup_gain =
        Number(node["anti_windup_gain"], file, section + ".anti_windup_gain");
  }
  if (node["derivative_on_measurement"]) {
    pid->derivative_on_measurement =
        yaml::As<bool>(node["derivative_on_measurement"], file,
                       section + ".derivative_on_measurement", "true or false");
  }
}

void ParsePidCascade(const YAML::Node& node, const std::string& file,
                     PidCascadeSettings* s) {
  yaml::RejectUnknownKeys(
      node, {"inner", "outer", "outer_output_scale", "theta_ref_limit"}, file, "pid_pid");
  if (node["inner"]) ParsePid(node["inner"], file, "pid_pid.inner", &s->inner);
  if (node["outer"]) ParsePid(node["outer"], file, "pid_pid.outer", &s->outer);
  if (node["outer_output_scale"]) {
    s->outer_output_scale =
        Number(node["outer_output_scale"], file, "pid_pid.outer_output_scale");
  }
  if (node["theta_ref_limit"]) {
    s->theta_ref_limit = Number(node["theta_ref_limit"], file, "pid_pid.theta_ref_limit");
  }
}

// A scalar, or a list of numbers (per state).
Eigen::VectorXd Vector(const YAML::Node& node, const std::string& file,
                       const std::string& field) {
  if (!node.IsSequence()) return Eigen::VectorXd::Constant(1, Number(node, file, field));
  if (node.size() == 0)
    throw InputError(file, field, "expected a number or a list of numbers");
  Eigen::VectorXd v(node.size());
  for (std::size_t i = 0; i < node.size(); ++i) v(i) = Number(node[i], file, field);
  return v;
}

void ParseLqgLoop(const YAML::Node& node, const std::string& file,
                  const std::string& section, LqgLoopSettings* s) {
  yaml::RejectUnknownKeys(node, {"q", "qi", "r", "qn", "rn"}, file, section);
  if (node["q"]) s->q = Vector(node["q"], file, section + ".q");
  if (node["qi"]) s->qi = Number(node["qi"], file, section + ".qi");
  if (node["r"]) s->r = Number(node["r"], file, section + ".r");
  if (node["qn"]) s->qn = Vector(node["qn"], file, section + ".qn");
  if (node["rn"]) s->rn = Number(node["rn"], file, section + ".rn");
  try {
    s->Validate();
  } catch (const std::invalid_argument& e) {
    throw InputError(file, section, e.what());
  }
}

void ParseLqgStudy(const YAML::Node& node, const std::string& file, LqgStudySettings* s) {
  yaml::RejectUnknownKeys(node, {"inner", "outer", "theta_ref_limit"}, file, "lqg_lqg");
  if (node["inner"]) ParseLqgLoop(node["inner"], file, "lqg_lqg.inner", &s->inner);
  if (node["outer"]) ParseLqgLoop(node["outer"], file, "lqg_lqg.outer", &s->outer);
  if (node["theta_ref_limit"]) {
    s->theta_ref_limit = Number(node["theta_ref_limit"], file, "lqg_lqg.theta_ref_limit");
  }
}

void ParseFblStudy(const YAML::Node& node, const std::string& file, FblStudySettings* s) {
  yaml::RejectUnknownKeys(node, {"k", "alpha", "qn", "rn", "outer", "theta_ref_limit"},
                          file, "fbl_lqg");
  if (node["k"]) s->k = Number(node["k"], file, "fbl_lqg.k");
  if (node["alpha"]) s->alpha = Number(node["alpha"], file, "fbl_lqg.alpha");
  if (node["qn"]) s->qn = Vector(node["qn"], file, "fbl_lqg.qn");
  if (node["rn"]) s->rn = Number(node["rn"], file, "fbl_lqg.rn");
  if (node["outer"]) ParseLqgLoop(node["outer"], file, "fbl_lqg.outer", &s->outer);
  if (node["theta_ref_limit"]) {
    s->theta_ref_limit = Number(node["theta_ref_limit"], file, "fbl_lqg.theta_ref_limit");
  }
}

void ParseMpcStudy(const YAML::Node& node, const std::string& file,
                   const std::string& section, MpcStudySettings* s) {
  yaml::RejectUnknownKeys(
      node,
      {"prediction_horizon", "control_horizon", "output_weight", "input_weight",
       "input_rate_weight", "theta_bound", "slack_weight", "state_noise",
       "disturbance_noise", "measurement_noise", "backend", "formulation", "rho_grid",
       "outer", "theta_ref_limit", "qp_tolerance"},
      file, section);
  const auto num = [&](const char* key, double* v) {
    if (node[key]) *v = Number(node[key], file, section + "." + key);
  };
  const auto positive_int = [&](const char* key, int* v) {
    if (!node[key]) return;
    *v = yaml::As<int>(node[key], file, section + "." + key, "an integer");
    if (*v < 1) throw InputError(file, section + "." + key, "must be >= 1");
  };
  positive_int("prediction_horizon", &s->prediction_horizon);
  positive_int("control_horizon", &s->control_horizon);
  if (s->control_horizon > s->prediction_horizon) {
    throw InputError(file, section + ".control_horizon",
                     "must not exceed prediction_horizon");
  }
  num("output_weight", &s->output_weight);
  num("input_weight", &s->input_weight);
  num("input_rate_weight", &s->input_rate_weight);
  num("theta_bound", &s->theta_bound);
  num("slack_weight", &s->slack_weight);
  num("state_noise", &s->state_noise);
  num("disturbance_noise", &s->disturbance_noise);
  num("measurement_noise", &s->measurement_noise);
  num("theta_ref_limit", &s->theta_ref_limit);
  num("qp_tolerance", &s->qp_tolerance);
  if (!(s->qp_tolerance > 0.0)) {
    throw InputError(file, section + ".qp_tolerance", "must be > 0");
  }
  if (node["backend"]) {
    s->backend = yaml::As<std::string>(node["backend"], file, section + ".backend",
                                       "a QP backend id");
  }
  if (node["formulation"]) {
    s->formulation = yaml::As<std::string>(
        node["formulation"], file, section + ".formulation", "condensed or sparse");
    if (s->formulation != "condensed" && s->formulation != "sparse") {
      throw InputError(file, section + ".formulation", "expected condensed or sparse");
    }
  }
  if (node["rho_grid"]) {
    const Eigen::VectorXd g = Vector(node["rho_grid"], file, section + ".rho_grid");
    s->rho_grid.assign(g.data(), g.data() + g.size());
  }
  if (node["outer"]) ParseLqgLoop(node["outer"], file, section + ".outer", &s->outer);
}

const std::vector<std::string>& KnownControllers() {
  static const std::vector<std::string> known = {"pid_pid", "lqg_lqg", "fbl_lqg",
                                                 "ampc_lqg", "mpc_lqg"};
  return known;
}

StudyConfig FromNode(const YAML::Node& root, const std::string& file) {
  StudyConfig config;
  config.source = file;
  if (root.IsNull()) return config;
  std::vector<std::string> top = {"scenario", "controllers"};
  for (const std::string& c : KnownControllers()) top.push_back(c);
  yaml::RejectUnknownKeys(root, top, file, "");
  if (root["scenario"]) ParseScenario(root["scenario"], file, &config.scenario);
  if (root["controllers"]) {
    const YAML::Node& list = root["controllers"];
    if (!list.IsSequence() || list.size() == 0) {
      throw InputError(file, "controllers",
                       "expected a non-empty list of controller names");
    }
    config.controllers.clear();
    for (std::size_t i = 0; i < list.size(); ++i) {
      const std::string name = yaml::As<std::string>(
          list[i], file, "controllers[" + std::to_string(i) + "]", "a controller name");
      bool known = false;
      for (const std::string& k : KnownControllers()) known = known || k == name;
      if (!known) {
        throw InputError(file, "controllers[" + std::to_string(i) + "]",
                         "unknown controller '" + name + "'");
      }
      for (const std::string& seen : config.controllers) {
        if (seen == name) {
          throw InputError(file, "controllers",
                           "controller '" + name + "' is listed twice");
        }
      }
      config.controllers.push_back(name);
    }
  }
  if (root["pid_pid"]) ParsePidCascade(root["pid_pid"], file, &config.pid_pid);
  if (root["lqg_lqg"]) ParseLqgStudy(root["lqg_lqg"], file, &config.lqg_lqg);
  if (root["fbl_lqg"]) ParseFblStudy(root["fbl_lqg"], file, &config.fbl_lqg);
  if (root["ampc_lqg"])
    ParseMpcStudy(root["ampc_lqg"], file, "ampc_lqg", &config.ampc_lqg);
  if (root["mpc_lqg"]) ParseMpcStudy(root["mpc_lqg"], file, "mpc_lqg", &config.mpc_lqg);
  config.pid_pid.ts = config.scenario.ts;
  config.pid_pid.torque_limit = config.scenario.torque_limit;
  try {
    config.pid_pid.Validate();
  } catch (const std::invalid_argument& e) {
    throw InputError(file, "pid_pid", e.what());
  }
  return config;
}

}  // namespace

// The paper's Table 3 weights were tuned on another model in unstated units; on this
// plant they give an inner loop slower than the outer one and the robot falls within 5 s
// (the Kalman covariances carry over). The defaults below keep the paper's input weight
// and covariances and scale the state weights so that the inner loop is fast (poles near
// −530, −10, −1.8 rad/s) and the outer loop slow (−0.28 ± 0.17j, −0.93 rad/s);
// studies/paper_study.yaml states both sets.
LqgStudySettings PaperLqgSettings() {
  LqgStudySettings s;
  s.inner.q = Eigen::Vector2d(1000.0, 10.0);
  s.inner.qi = 3000.0;
  s.inner.r = 1e-5;
  s.inner.qn = Eigen::Vector2d(1.0, 1.0);
  s.inner.rn = 1.0;
  s.outer.q = Eigen::Vector2d(0.1, 1.0);
  s.outer.qi = 0.01;
  s.outer.r = 100.0;
  s.outer.qn = Eigen::Vector2d(0.1, 0.1);
  s.outer.rn = 1.0;
  return s;
}

// The paper's Table 5 gains (k = 10, α = 0.1: damping ratio 0.016) make the full plant
// fall at t ≈ 6 s; the defaults use a critically damped error at 10 rad/s (k = 100,
// α = 20), a Kalman filter with the sensor's variance, and the LQG position loop of
// lqg_lqg.
FblStudySettings PaperFblSettings() {
  FblStudySettings s;
  s.k = 100.0;
  s.alpha = 20.0;
  s.qn = Eigen::Vector2d(1.0, 100.0);
  s.rn = 1e-6;
  s.outer = PaperLqgSettings().outer;
  return s;
}

PidCascadeSettings StudyPidSettings() {
  PidCascadeSettings s = PidCascadeSettings::Paper();
  s.inner.kp = -200.0;
  s.inner.ki = -300.0;
  s.inner.kd = -20.0;
  s.outer.kp = 3.0;
  s.outer.ki = 0.3;
  s.outer.kd = 6.0;
  return s;
}

MpcStudySettings PaperMpcSettings() {
  MpcStudySettings s;
  s.outer = PaperLqgSettings().outer;
  return s;
}

StudyConfig ParseStudyConfig(const std::string& yaml_text, const std::string& origin) {
  YAML::Node root;
  try {
    root = YAML::Load(yaml_text);
  } catch (const YAML::ParserException& e) {
    throw InputError(origin, "",
                     "is not valid YAML (line " + std::to_string(e.mark.line + 1) + ": " +
                         e.msg + ")");
  }
  return FromNode(root, origin);
}

StudyConfig LoadStudyConfig(const std::filesystem::path& path) {
  return FromNode(yaml::LoadFile(path.string()), path.string());
}

}  // namespace ampc
