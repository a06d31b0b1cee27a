#include "ampc/models/plant_parameters.h"

#include <cmath>
#include <fstream>
#include <stdexcept>
#include <string>

#include <gtest/gtest.h>

#include "ampc/common/input_error.h"

namespace ampc {
namespace {

// The field an InputError names, or "" when parsing succeeds.
std::string FieldOf(const std::string& yaml) {
  try {
    ParsePlantParameters(yaml, "test.yaml");
  } catch (const InputError& e) {
    EXPECT_EQ(e.file(), "test.yaml");
    return e.field();
  }
  return "";
}

TEST(PlantParametersTest, DefaultsAreTheSpecTable) {
  const PlantParameters p;
  EXPECT_NO_THROW(p.Validate());
  EXPECT_EQ(p.num_links(), 4);
  EXPECT_EQ(p.num_coordinates(), 5);
  EXPECT_DOUBLE_EQ(p.base_mass, 18.0);
  EXPECT_DOUBLE_EQ(p.wheel_radius, 0.15);
  EXPECT_DOUBLE_EQ(p.rho(), 0.2);
  // M_e = M + J_w/R² = 18 + 0.0225/0.0225.
  EXPECT_DOUBLE_EQ(p.effective_base_mass(), 19.0);
  EXPECT_NEAR(p.arm_setpoint[2], 10.0 * M_PI / 180.0, 1e-15);
}

TEST(PlantParametersTest, YamlOverridesAndKeepsDefaults) {
  const PlantParameters p = ParsePlantParameters(
      "base_mass: 20\npayload: 0.2\narm_setpoint_deg: [0, 5, -5]\nservo_kp: [1, 2, 3]\n");
  EXPECT_DOUBLE_EQ(p.base_mass, 20.0);
  EXPECT_DOUBLE_EQ(p.payload, 0.2);
  EXPECT_DOUBLE_EQ(p.rho(), 0.4);
  EXPECT_NEAR(p.arm_setpoint[1], 5.0 * M_PI / 180.0, 1e-15);
  EXPECT_DOUBLE_EQ(p.servo_kp[2], 3.0);
  EXPECT_DOUBLE_EQ(p.wheel_radius, 0.15);  // Untouched default.
  EXPECT_NO_THROW(ParsePlantParameters(""));
}

TEST(PlantParametersTest, DifferentArmIsAChangeOfParameters) {
  const PlantParameters p = ParsePlantParameters(
      "link_masses: [1, 1]\nlink_lengths: [0.3, 0.3]\nservo_kp: [50]\nservo_kd: [2]\n"
      "arm_setpoint_deg: [0]\n");
  EXPECT_EQ(p.num_links(), 2);
  EXPECT_DOUBLE_EQ(p.rho(), 1.0);
}

TEST(PlantParametersTest, BadValuesNameTheField) {
  EXPECT_EQ(FieldOf("link_masses: [1.5, -0.7, 0.4, 0.2]"), "link_masses[1]");
  EXPECT_EQ(FieldOf("link_lengths: [0.2, 0.2, 0, 0.1]"), "link_lengths[2]");
  EXPECT_EQ(FieldOf("base_mass: -1"), "base_mass");
  EXPECT_EQ(FieldOf("wheel_radius: 0"), "wheel_radius");
  EXPECT_EQ(FieldOf("torque_limit: .nan"), "torque_limit");
  EXPECT_EQ(FieldOf("payload: -0.1"), "payload");
  EXPECT_EQ(FieldOf("base_mass: heavy"), "base_mass");
  EXPECT_EQ(FieldOf("servo_kp: [1, 2]"), "servo_kp");
  EXPECT_EQ(FieldOf("link_masses: 3"), "link_masses");
  EXPECT_EQ(FieldOf("link_masses: [1, x, 2, 3]"), "link_masses[1]");
  EXPECT_EQ(FieldOf("link_mass: [1, 2, 3, 4]"), "link_mass");  // Typo: unknown key.
  EXPECT_EQ(FieldOf("link_masses: []"), "link_masses");
  EXPECT_THROW(ParsePlantParameters("[1, 2"), InputError);
  EXPECT_THROW(ParsePlantParameters("- 1\n- 2\n"), InputError);
}

TEST(PlantParametersTest, ValidateThrowsInvalidArgumentWithFieldFirst) {
  PlantParameters p;
  p.link_masses[0] = 0.0;
  try {
    p.Validate();
    FAIL() << "expected std::invalid_argument";
  } catch (const std::invalid_argument& e) {
    EXPECT_EQ(std::string(e.what()).rfind("link_masses[0]", 0), 0u) << e.what();
  }
}

TEST(PlantParametersTest, LoadsAFileAndReportsAMissingOne) {
  const std::string path = ::testing::TempDir() + "/plant_parameters_test.yaml";
  {
    std::ofstream out(path);
    out << "gravity: 9.80665\n";
  }
  EXPECT_DOUBLE_EQ(LoadPlantParameters(path).gravity, 9.80665);
  try {
    LoadPlantParameters(path + ".missing");
    FAIL() << "expected InputError";
  } catch (const InputError& e) {
    EXPECT_EQ(e.file(), path + ".missing");
  }
}

}  // namespace
}  // namespace ampc

namespace ampc {
namespace {

TEST(PlantParametersTest, ShippedFileEqualsTheDefaults) {
  const PlantParameters a = LoadPlantParameters(std::string(AMPC_TEST_DATA_DIR) +
                                                "/../models/default_plant.yaml");
  const PlantParameters b;
  EXPECT_EQ(a.base_mass, b.base_mass);
  EXPECT_EQ(a.wheel_inertia, b.wheel_inertia);
  EXPECT_EQ(a.torque_limit, b.torque_limit);
  EXPECT_EQ(a.link_masses, b.link_masses);
  EXPECT_EQ(a.link_lengths, b.link_lengths);
  EXPECT_EQ(a.servo_kp, b.servo_kp);
  EXPECT_EQ(a.servo_kd, b.servo_kd);
  for (int i = 0; i < 3; ++i) EXPECT_NEAR(a.arm_setpoint[i], b.arm_setpoint[i], 1e-16);
}

}  // namespace
}  // namespace ampc
