// The plant table: lookups, errors naming the field, registration and parameter checks.

#include <string>

#include <gtest/gtest.h>

#include "ampc/common/input_error.h"
#include "ampc/models/plants/plant.h"

namespace ampc {
namespace {

std::string ErrorOf(const std::function<void()>& f) {
  try {
    f();
  } catch (const InputError& e) {
    return e.what();
  }
  return "(no error)";
}

TEST(PlantTableTest, UnknownPlantNamesTheFieldAndTheKnownOnes) {
  EXPECT_EQ(FindPlant("no_such_plant"), nullptr);
  const std::string e = ErrorOf([] { GetPlant("cart_pol", "", "plant.model"); });
  EXPECT_NE(e.find("plant.model"), std::string::npos) << e;
  EXPECT_NE(e.find("unknown plant 'cart_pol'"), std::string::npos) << e;
  EXPECT_NE(e.find("did you mean 'cart_pole'"), std::string::npos) << e;
  EXPECT_NE(e.find("known: "), std::string::npos) << e;
  EXPECT_NE(e.find("quadruple_tank"), std::string::npos) << e;
}

TEST(PlantTableTest, UnknownFidelity) {
  const std::string e =
      ErrorOf([] { GetPlant("quadruple_tank", "sideways", "plant.fidelity"); });
  EXPECT_NE(e.find("plant.fidelity"), std::string::npos) << e;
  EXPECT_NE(e.find("no fidelity 'sideways'"), std::string::npos) << e;
  EXPECT_NE(e.find("minimum_phase, nonminimum_phase"), std::string::npos) << e;
  EXPECT_NE(ErrorOf([] { GetPlant("cart_pole", "full", "f"); }).find("no fidelity"),
            std::string::npos);
}

TEST(PlantTableTest, ParametersFromValuesAreChecked) {
  const auto plant = GetPlant("cart_pole", "", "plant");
  const Eigen::VectorXd p = PlantParametersFrom(
      *plant, {{"mass_pole", 0.2}, {"payload", 0.05}}, "f.yaml", "plant");
  EXPECT_EQ(p(plant->ParameterIndex("mass_pole")), 0.2);
  EXPECT_EQ(p(plant->ParameterIndex("payload")), 0.05);
  EXPECT_EQ(p(plant->ParameterIndex("mass_cart")), 1.0);
  EXPECT_EQ(PlantParametersFrom(*plant, {}, "f", "plant"), plant->DefaultParameters());

  std::string e = ErrorOf([&] {
    PlantParametersFrom(*plant, {{"mass_pole", 0.0}}, "f.yaml", "plant");
  });
  EXPECT_NE(e.find("f.yaml"), std::string::npos) << e;
  EXPECT_NE(e.find("plant.mass_pole"), std::string::npos) << e;
  EXPECT_NE(e.find("must be > 0"), std::string::npos) << e;
  e = ErrorOf([&] { PlantParametersFrom(*plant, {{"payload", -1.0}}, "f", "plant"); });
  EXPECT_NE(e.find("plant.payload"), std::string::npos) << e;
  EXPECT_NE(e.find("must be >= 0, got -1"), std::string::npos) << e;
  e = ErrorOf([&] {
    PlantParametersFrom(*plant, {{"gravity", std::nan("")}}, "f", "plant");
  });
  EXPECT_NE(e.find("finite"), std::string::npos) << e;
  e = ErrorOf([&] {
    PlantParametersFrom(*plant, {{"failure_angle", 4.0}}, "f", "plant");
  });
  EXPECT_NE(e.find("must be <= 3.14159"), std::string::npos) << e;
  e = ErrorOf([&] { PlantParametersFrom(*plant, {{"mass_pol", 1.0}}, "f", "plant"); });
  EXPECT_NE(e.find("plant.mass_pol"), std::string::npos) << e;
  EXPECT_NE(e.find("did you mean 'mass_pole'"), std::string::npos) << e;
}

TEST(PlantTableTest, IndicesByName) {
  const auto plant = GetPlant("planar_quadrotor", "", "plant");
  EXPECT_EQ(plant->StateIndex("phi"), 2);
  EXPECT_EQ(plant->InputIndex("u2"), 1);
  EXPECT_EQ(plant->OutputIndex("y"), 1);
  EXPECT_EQ(plant->ParameterIndex("payload"), 4);
  EXPECT_EQ(plant->StateIndex("nope"), -1);
  EXPECT_TRUE(plant->parameters()[4].steps);
  EXPECT_FALSE(plant->parameters()[0].steps);
}

TEST(PlantTableTest, RegisterAndReplace) {
  PlantDefinition d = *FindPlant("cart_pole");
  // A built-in name is taken, and cannot be replaced.
  EXPECT_THROW(RegisterPlant(d), std::invalid_argument);
  EXPECT_THROW(ReplacePlant(d), std::invalid_argument);
  d.name = "";
  EXPECT_THROW(RegisterPlant(d), std::invalid_argument);
  d.name = "plant_table_test_copy";
  PlantDefinition no_factory = d;
  no_factory.build = nullptr;
  EXPECT_THROW(RegisterPlant(no_factory), std::invalid_argument);
  RegisterPlant(d);
  EXPECT_THROW(RegisterPlant(d), std::invalid_argument);
  const std::vector<std::string> names = RegisteredPlants();
  EXPECT_EQ(names.back(), "plant_table_test_copy");
  d.description = "replaced";
  ReplacePlant(d);
  EXPECT_EQ(FindPlant("plant_table_test_copy")->description, "replaced");
  EXPECT_EQ(RegisteredPlants().size(), names.size());
  d.name = "plant_table_test_new";
  ReplacePlant(d);  // adds
  EXPECT_EQ(RegisteredPlants().back(), "plant_table_test_new");
  EXPECT_EQ(GetPlant("plant_table_test_new", "", "p")->nx(), 4);
}

}  // namespace
}  // namespace ampc
