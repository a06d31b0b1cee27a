// `ampc plants`: the plant table, one block per row (name, description, source,
// fidelities, states, inputs with limits, outputs, parameters with defaults), as plain
// text or, with --json, as one JSON document.

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <iostream>
#include <memory>
#include <sstream>
#include <string>
#include <vector>

#include "ampc/common/number_text.h"
#include "ampc/models/plants/plant.h"
#include "ampc/studies/cli/commands_internal.h"

namespace ampc::cli {

namespace {

struct PlantsOptions {
  std::vector<std::string> names;  // empty: every row
  bool json = false;
};

// One fidelity of a row, built ("" for a row with none).
struct PlantsVariant {
  std::string fidelity;
  std::shared_ptr<const Plant> plant;
};

std::vector<PlantsVariant> PlantsVariantsOf(const PlantDefinition& d) {
  std::vector<PlantsVariant> v;
  if (d.fidelities.empty()) {
    v.push_back({"", GetPlant(d.name, "", "plants")});
  } else {
    for (const std::string& f : d.fidelities)
      v.push_back({f, GetPlant(d.name, f, "plants")});
  }
  return v;
}

std::string PlantsSignalText(const SignalSpec& s) {
  return s.unit.empty() ? s.name : s.name + " [" + s.unit + "]";
}

std::string PlantsSignalsText(const std::vector<SignalSpec>& signals) {
  std::string text;
  for (const SignalSpec& s : signals)
    text += (text.empty() ? "" : ", ") + PlantsSignalText(s);
  return text;
}

std::string PlantsRangeText(const PlantParameterSpec& s) {
  const bool low = std::isfinite(s.min), high = std::isfinite(s.max);
  std::string text;
  if (low) text += (s.min_exclusive ? "> " : ">= ") + NumberText(s.min);
  if (high) text += (low ? ", " : "") + std::string("<= ") + NumberText(s.max);
  return text;
}

void PrintPlantText(const PlantDefinition& d, std::ostream& out) {
  const std::vector<PlantsVariant> variants = PlantsVariantsOf(d);
  const Plant& first = *variants.front().plant;
  out << d.name << ": " << d.description << "\n";
  out << "  source: " << d.source << "\n";
  if (!d.fidelities.empty()) {
    std::string list;
    for (const std::string& f : d.fidelities) list += (list.empty() ? "" : ", ") + f;
    out << "  fidelities: " << list << " (default " << d.fidelities.front() << ")\n";
  }
  // States (and outputs) per fidelity where they differ.
  for (std::size_t i = 0; i < variants.size(); ++i) {
    const Plant& plant = *variants[i].plant;
    const bool same = i > 0 && PlantsSignalsText(plant.states()) ==
                                   PlantsSignalsText(variants[0].plant->states());
    if (same) continue;
    const bool label =
        variants.size() > 1 &&
        !std::all_of(variants.begin() + 1, variants.end(), [&](const PlantsVariant& v) {
          return PlantsSignalsText(v.plant->states()) ==
                 PlantsSignalsText(variants[0].plant->states());
        });
    out << "  states" << (label ? " (" + variants[i].fidelity + ")" : "") << ": "
        << PlantsSignalsText(plant.states()) << "\n";
  }
  Eigen::VectorXd lo, hi;
  first.InputLimits(first.DefaultParameters(), &lo, &hi);
  out << "  inputs: ";
  for (int i = 0; i < first.nu(); ++i) {
    out << (i ? ", " : "") << PlantsSignalText(first.inputs()[i]) << " in ["
        << NumberText(lo(i)) << ", " << NumberText(hi(i)) << "]";
  }
  out << "\n  outputs: " << PlantsSignalsText(first.outputs()) << "\n";
  out << "  parameters:\n";
  for (std::size_t k = 0; k < first.parameters().size(); ++k) {
    const PlantParameterSpec& s = first.parameters()[k];
    out << "    " << s.name << " = " << NumberText(s.value);
    for (std::size_t i = 1; i < variants.size(); ++i) {
      const auto& other = variants[i].plant->parameters();
      if (k < other.size() && other[k].name == s.name && other[k].value != s.value) {
        out << " (" << variants[i].fidelity << ": " << NumberText(other[k].value) << ")";
      }
    }
    out << (s.unit.empty() ? "" : " " + s.unit) << "  " << s.doc;
    const std::string range = PlantsRangeText(s);
    if (!range.empty()) out << "; " << range;
    if (s.steps) out << "; steps";
    out << "\n";
  }
}

std::string PlantsJsonString(const std::string& s) {
  std::string out = "\"";
  for (const char c : s) {
    switch (c) {
      case '"':
        out += "\\\"";
        break;
      case '\\':
        out += "\\\\";
        break;
      case '\n':
        out += "\\n";
        break;
      default:
        if (static_cast<unsigned char>(c) < 0x20) {
          char buf[8];
          std::snprintf(buf, sizeof buf, "\\u%04x", c);
          out += buf;
        } else {
          out += c;
        }
    }
  }
  return out + "\"";
}

std::string PlantsJsonNumber(double v) {
  if (std::isfinite(v)) return NumberText(v);
  return v > 0 ? "\"inf\"" : (v < 0 ? "\"-inf\"" : "\"nan\"");
}

std::string PlantsJsonSignals(const std::vector<SignalSpec>& signals) {
  std::string out = "[";
  for (std::size_t i = 0; i < signals.size(); ++i) {
    out += (i ? ", " : "") + std::string("{\"name\": ") +
           PlantsJsonString(signals[i].name) +
           ", \"unit\": " + PlantsJsonString(signals[i].unit) +
           ", \"doc\": " + PlantsJsonString(signals[i].doc) + "}";
  }
  return out + "]";
}

std::string PlantJson(const PlantDefinition& d) {
  std::ostringstream out;
  out << "{\"name\": " << PlantsJsonString(d.name)
      << ", \"description\": " << PlantsJsonString(d.description)
      << ", \"source\": " << PlantsJsonString(d.source) << ", \"fidelities\": [";
  const std::vector<PlantsVariant> variants = PlantsVariantsOf(d);
  for (std::size_t i = 0; i < variants.size(); ++i) {
    const Plant& plant = *variants[i].plant;
    Eigen::VectorXd lo, hi;
    plant.InputLimits(plant.DefaultParameters(), &lo, &hi);
    out << (i ? ", " : "") << "{\"fidelity\": " << PlantsJsonString(variants[i].fidelity)
        << ", \"states\": " << PlantsJsonSignals(plant.states())
        << ", \"inputs\": " << PlantsJsonSignals(plant.inputs())
        << ", \"input_limits\": [";
    for (int k = 0; k < plant.nu(); ++k) {
      out << (k ? ", " : "") << "[" << PlantsJsonNumber(lo(k)) << ", "
          << PlantsJsonNumber(hi(k)) << "]";
    }
    out << "], \"outputs\": " << PlantsJsonSignals(plant.outputs())
        << ", \"parameters\": [";
    for (std::size_t k = 0; k < plant.parameters().size(); ++k) {
      const PlantParameterSpec& s = plant.parameters()[k];
      out << (k ? ", " : "") << "{\"name\": " << PlantsJsonString(s.name)
          << ", \"default\": " << PlantsJsonNumber(s.value)
          << ", \"unit\": " << PlantsJsonString(s.unit)
          << ", \"doc\": " << PlantsJsonString(s.doc)
          << ", \"min\": " << PlantsJsonNumber(s.min)
          << ", \"max\": " << PlantsJsonNumber(s.max)
          << ", \"min_exclusive\": " << (s.min_exclusive ? "true" : "false")
          << ", \"steps\": " << (s.steps ? "true" : "false") << "}";
    }
    out << "]}";
  }
  out << "]}";
  return out.str();
}

int RunPlants(const PlantsOptions& options) {
  std::vector<std::shared_ptr<const PlantDefinition>> rows;
  if (options.names.empty()) {
    for (const std::string& name : RegisteredPlants()) rows.push_back(FindPlant(name));
  } else {
    for (const std::string& name : options.names) {
      (void)GetPlant(name, "", "plants");  // an unknown name is an InputError
      rows.push_back(FindPlant(name));
    }
  }
  if (options.json) {
    std::cout << "[";
    for (std::size_t i = 0; i < rows.size(); ++i) {
      std::cout << (i ? ",\n " : "") << PlantJson(*rows[i]);
    }
    std::cout << "]\n";
    return 0;
  }
  for (std::size_t i = 0; i < rows.size(); ++i) {
    if (i) std::cout << "\n";
    PrintPlantText(*rows[i], std::cout);
  }
  return 0;
}

}  // namespace

void RegisterPlantsCommand(CLI::App& app, Action* action) {
  auto [sub, options] = AddCommand<PlantsOptions>(
      app, action, "plants",
      "List the plant table: each plant's states, inputs, outputs and parameters",
      RunPlants);
  sub->add_option("names", options->names, "Only these plants (default: every row)");
  sub->add_flag("--json", options->json, "One JSON document instead of text");
}

}  // namespace ampc::cli
