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
