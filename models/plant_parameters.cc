#include "ampc/models/plant_parameters.h"

#include <cmath>
#include <fstream>
#include <sstream>
#include <stdexcept>

#include <yaml-cpp/yaml.h>

#include "ampc/common/input_error.h"
#include "ampc/common/input_file.h"
#include "ampc/common/number_text.h"
#include "ampc/common/yaml_fields_internal.h"

namespace ampc {
namespace {

constexpr double kPi = 3.14159265358979323846;

void Require(bool ok, const std::string& field, const std::string& problem) {
  if (!ok) throw std::invalid_argument(field + ": " + problem);
}

void CheckScalar(double v, const std::string& field, bool strictly_positive) {
  Require(std::isfinite(v), field, "must be finite");
  if (strictly_positive) {
    Require(v > 0.0, field, "must be > 0, got " + std::to_string(v));
  } else {
    Require(v >= 0.0, field, "must be >= 0, got " + std::to_string(v));
  }
}

void CheckList(const std::vector<double>& v, const std::string& field, size_t size,
               bool strictly_positive, bool check_sign = true) {
  Require(
      v.size() == size, field,
      "must have " + std::to_string(size) + " entries, got " + std::to_string(v.size()));
  for (size_t i = 0; i < v.size(); ++i) {
    const std::string f = field + "[" + std::to_string(i) + "]";
    if (check_sign) {
      CheckScalar(v[i], f, strictly_positive);
    } else {
      Require(std::isfinite(v[i]), f, "must be finite");
    }
  }
}

}  // namespace

void PlantParameters::Validate() const {
  CheckScalar(base_mass, "base_mass", true);
  CheckScalar(wheel_inertia, "wheel_inertia", false);
  CheckScalar(wheel_radius, "wheel_radius", true);
  CheckScalar(track_width, "track_width", true);
  CheckScalar(gravity, "gravity", false);
  CheckScalar(friction_x, "friction_x", false);
  CheckScalar(friction_theta0, "friction_theta0", false);
  CheckScalar(torque_limit, "torque_limit", true);
  CheckScalar(payload, "payload", false);
  const size_t n = link_masses.size();
  Require(n >= 1 && n <= static_cast<size_t>(kMaxLinks), "link_masses",
          "must have 1 to " + std::to_string(kMaxLinks) + " entries, got " +
              std::to_string(n));
  CheckList(link_masses, "link_masses", n, true);
  CheckList(link_lengths, "link_lengths", n, true);
  CheckList(servo_kp, "servo_kp", n - 1, false);
  CheckList(servo_kd, "servo_kd", n - 1, false);
  CheckList(arm_setpoint, "arm_setpoint_deg", n - 1, false, false);
}

PlantParameters ParsePlantParameters(const std::string& yaml_text,
                                     const std::string& source) {
  const YAML::Node root = yaml::LoadText(yaml_text, source);
  PlantParameters p;
  if (root.IsNull()) return p;
  if (!root.IsMap()) throw InputError(source, "", "must be a YAML map of parameters");

  const auto scalar = [&](const std::string& key, double* out) {
    if (const YAML::Node n = root[key]) *out = yaml::Number(n, source, key);
  };
  const auto list = [&](const std::string& key, std::vector<double>* out, double scale) {
    const YAML::Node n = root[key];
    if (!n) return;
    out->clear();
    for (double v : yaml::Numbers(n, source, key)) out->push_back(v * scale);
  };
  yaml::RejectUnknownKeys(
      root,
      {"base_mass", "wheel_inertia", "wheel_radius", "track_width", "gravity",
       "friction_x", "friction_theta0", "torque_limit", "payload", "link_masses",
       "link_lengths", "servo_kp", "servo_kd", "arm_setpoint_deg"},
      source, "");
  scalar("base_mass", &p.base_mass);
  scalar("wheel_inertia", &p.wheel_inertia);
  scalar("wheel_radius", &p.wheel_radius);
  scalar("track_width", &p.track_width);
  scalar("gravity", &p.gravity);
  scalar("friction_x", &p.friction_x);
  scalar("friction_theta0", &p.friction_theta0);
  scalar("torque_limit", &p.torque_limit);
  scalar("payload", &p.payload);
  list("link_masses", &p.link_masses, 1.0);
  list("link_lengths", &p.link_lengths, 1.0);
  list("servo_kp", &p.servo_kp, 1.0);
  list("servo_kd", &p.servo_kd, 1.0);
  list("arm_setpoint_deg", &p.arm_setpoint, kPi / 180.0);
  try {
    p.Validate();
  } catch (const std::invalid_argument& e) {
    const std::string what = e.what();
    const size_t colon = what.find(": ");
    if (colon == std::string::npos) throw InputError(source, "", what);
    throw InputError(source, what.substr(0, colon), what.substr(colon + 2));
  }
  return p;
}

namespace {

// The degrees whose reading (× π/180, as the parser does) gives back exactly `rad`, where
// one within a few ulps of rad·180/π does (else the nearest).
double DegreesThatReadBack(double rad) {
  const double guess = rad * (180.0 / kPi);
  double d = guess;
  for (int step = 0; step < 8 && d * (kPi / 180.0) != rad; ++step) {
    d = std::nextafter(d, d * (kPi / 180.0) < rad ? HUGE_VAL : -HUGE_VAL);
  }
  return d * (kPi / 180.0) == rad ? d : guess;
}

}  // namespace

std::string PlantParametersYaml(const PlantParameters& p) {
  std::string s;
  const auto scalar = [&s](const char* key, double v) {
    s += std::string(key) + ": " + NumberText(v) + "\n";
  };
  const auto list = [&s](const char* key, const std::vector<double>& v) {
    s += std::string(key) + ": " + NumberListText(v) + "\n";
  };
  scalar("base_mass", p.base_mass);
  scalar("wheel_inertia", p.wheel_inertia);
  scalar("wheel_radius", p.wheel_radius);
  scalar("track_width", p.track_width);
  scalar("gravity", p.gravity);
  scalar("friction_x", p.friction_x);
  scalar("friction_theta0", p.friction_theta0);
  scalar("torque_limit", p.torque_limit);
  scalar("payload", p.payload);
  list("link_masses", p.link_masses);
  list("link_lengths", p.link_lengths);
  list("servo_kp", p.servo_kp);
  list("servo_kd", p.servo_kd);
  std::vector<double> deg;
  for (double rad : p.arm_setpoint) deg.push_back(DegreesThatReadBack(rad));
  list("arm_setpoint_deg", deg);
  return s;
}

PlantParameters LoadPlantParameters(const std::string& path) {
  return ParsePlantParameters(ReadInputFile(path), path);
}

}  // namespace ampc
