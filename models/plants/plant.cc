#include "ampc/models/plants/plant.h"

#include <cmath>
#include <stdexcept>
#include <utility>

#include "ampc/common/closest_name.h"
#include "ampc/common/input_error.h"
#include "ampc/common/name_table.h"
#include "ampc/common/number_text.h"
#include "ampc/models/plants/builtin_plants_internal.h"

namespace ampc {

// --- Plant's helpers -----------------------------------------------------------------

namespace {

template <typename Specs>
int PlantIndexOfName(const Specs& specs, std::string_view name) {
  for (std::size_t i = 0; i < specs.size(); ++i) {
    if (specs[i].name == name) return static_cast<int>(i);
  }
  return -1;
}

}  // namespace

Eigen::VectorXd Plant::DefaultParameters() const {
  const auto& specs = parameters();
  Eigen::VectorXd p(specs.size());
  for (std::size_t i = 0; i < specs.size(); ++i) {
    p(static_cast<Eigen::Index>(i)) = specs[i].value;
  }
  return p;
}

int Plant::ParameterIndex(std::string_view name) const {
  return PlantIndexOfName(parameters(), name);
}
int Plant::StateIndex(std::string_view name) const {
  return PlantIndexOfName(states(), name);
}
int Plant::InputIndex(std::string_view name) const {
  return PlantIndexOfName(inputs(), name);
}
int Plant::OutputIndex(std::string_view name) const {
  return PlantIndexOfName(outputs(), name);
}

// --- Parameter values ----------------------------------------------------------------

namespace {

// Empty when `v` is valid for `spec`, else the problem.
std::string PlantParameterProblem(const PlantParameterSpec& spec, double v) {
  if (!std::isfinite(v)) return "must be a finite number";
  if (spec.min_exclusive ? !(v > spec.min) : !(v >= spec.min)) {
    return std::string("must be ") + (spec.min_exclusive ? "> " : ">= ") +
           NumberText(spec.min) + ", got " + NumberText(v);
  }
  if (!(v <= spec.max)) {
    return "must be <= " + NumberText(spec.max) + ", got " + NumberText(v);
  }
  return "";
}

}  // namespace

Eigen::VectorXd PlantParametersFrom(
    const Plant& plant, const std::vector<std::pair<std::string, double>>& values,
    const std::string& file, const std::string& field_prefix) {
  const auto& specs = plant.parameters();
  Eigen::VectorXd p = plant.DefaultParameters();
  const auto field = [&field_prefix](const std::string& name) {
    return field_prefix.empty() ? name : field_prefix + "." + name;
  };
  for (const auto& [name, value] : values) {
    const int i = plant.ParameterIndex(name);
    if (i < 0) {
      std::vector<std::string> known;
      for (const PlantParameterSpec& s : specs) known.push_back(s.name);
      const std::string closest = ClosestName(name, known);
      throw InputError(file, field(name),
                       "unknown parameter of plant '" + plant.name() + "'" +
                           (closest.empty() ? "" : " (did you mean '" + closest + "'?)") +
                           " (known: " + JoinNames(known) + ")");
    }
    const std::string problem = PlantParameterProblem(specs[i], value);
    if (!problem.empty()) throw InputError(file, field(name), problem);
    p(i) = value;
  }
  return p;
}

// --- The table -----------------------------------------------------------------------

namespace {

std::vector<PlantDefinition> BuiltInPlantRows() {
  std::vector<PlantDefinition> rows;
  rows.push_back(RobotPlantDefinition());
  rows.push_back(CartPolePlantDefinition());
  rows.push_back(PlanarQuadrotorPlantDefinition());
  rows.push_back(QuadrupleTankPlantDefinition());
  return rows;
}

void CheckPlantDefinition(const PlantDefinition& d) {
  if (d.name.empty()) throw std::invalid_argument("a plant needs a name");
  if (!d.build) throw std::invalid_argument("plant '" + d.name + "' has no factory");
  for (std::size_t i = 0; i < d.fidelities.size(); ++i) {
    if (d.fidelities[i].empty()) {
      throw std::invalid_argument("plant '" + d.name + "': a fidelity needs a name");
    }
    for (std::size_t j = 0; j < i; ++j) {
      if (d.fidelities[i] == d.fidelities[j]) {
        throw std::invalid_argument("plant '" + d.name + "': fidelity '" +
                                    d.fidelities[i] + "' is listed twice");
      }
    }
  }
}

using PlantTable = NameTable<PlantDefinition>;

PlantTable& ThePlantTable() {
  static PlantTable table("plant", CheckPlantDefinition, BuiltInPlantRows());
  return table;
}

}  // namespace

void RegisterPlant(PlantDefinition definition) {
  ThePlantTable().Add(std::move(definition));
}

void ReplacePlant(PlantDefinition definition) {
  ThePlantTable().Replace(std::move(definition));
}

std::shared_ptr<const PlantDefinition> FindPlant(std::string_view name) {
  return ThePlantTable().Find(name);
}

std::shared_ptr<const Plant> GetPlant(std::string_view name, const std::string& fidelity,
                                      const std::string& field) {
  const auto d = FindPlant(name);
  if (!d) {
    throw InputError("", field,
                     UnknownNameText("plant", std::string(name), RegisteredPlants(),
                                     /*suggest=*/true));
  }
  if (!fidelity.empty()) {
    bool known = false;
    for (const std::string& f : d->fidelities) known = known || f == fidelity;
    if (!known) {
      throw InputError(
          "", field,
          "plant '" + d->name + "' has no fidelity '" + fidelity + "' (known: " +
              (d->fidelities.empty() ? std::string("none") : JoinNames(d->fidelities)) +
              ")");
    }
  }
  std::shared_ptr<const Plant> plant;
  try {
    plant = d->build(fidelity);
  } catch (const std::invalid_argument& e) {
    throw InputError("", field, "plant '" + d->name + "': " + e.what());
  }
  if (!plant) throw InputError("", field, "plant '" + d->name + "': factory gave none");
  return plant;
}

std::vector<std::string> RegisteredPlants() { return ThePlantTable().Names(); }

}  // namespace ampc
