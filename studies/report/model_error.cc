#include "ampc/studies/report/model_error.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <sstream>
#include <stdexcept>

#include <Eigen/Eigenvalues>

#include "ampc/common/csv.h"
#include "ampc/common/number_text.h"
#include "ampc/models/robot_linearization.h"
#include "ampc/studies/controllers/cascade_design.h"
#include "ampc/studies/controllers/registry.h"

namespace ampc {

namespace {

constexpr const char* kPlantModel = "plant";
constexpr const char* kAmpcDesignModel = "ampc_design";
constexpr const char* kMpcDesignModel = "mpc_design";

// The (pole, gain) of `model` at each ρ of the table, by ρ.
std::map<double, LeanResponse> ModelColumn(const ModelErrorTable& t,
                                           const std::string& model) {
  std::map<double, LeanResponse> c;
  for (const ModelErrorRow& r : t.rows) {
    if (r.model == model) c[r.rho_kg] = r.lean;
  }
  return c;
}

std::string KgText(double v) { return TableNumberText(v) + " kg"; }

// What the table means for the adaptation claim, from its numbers: how far scheduling
// moves the design model, how much closer to the plant it brings it, and the error both
// design models share.
std::string AdaptationReading(const ModelErrorTable& t) {
  const auto plant = ModelColumn(t, kPlantModel), ampc = ModelColumn(t, kAmpcDesignModel),
             mpc = ModelColumn(t, kMpcDesignModel);
  std::vector<double> rhos;  // where all three were computed
  for (const double rho : t.rhos) {
    if (plant.count(rho) && ampc.count(rho) && mpc.count(rho)) rhos.push_back(rho);
  }
  if (rhos.empty()) return "";
  struct Field {
    const char* what;
    const char* unit;
    const char* difference_unit;
    double LeanResponse::*member;
    bool relative;
  };
  std::ostringstream md;
  const double lo = rhos.front(), hi = rhos.back();
  const auto pole = [](const LeanResponse& r) { return r.unstable_pole; };
  if (lo == hi) {
    md << "At ρ = " << KgText(lo) << " (the table's only ρ) the AMPC's design pole is "
       << TableNumberText(pole(ampc.at(lo))) << " rad/s and the plant's "
       << TableNumberText(pole(plant.at(lo))) << " rad/s. ";
  } else {
    md << "Over ρ = " << TableNumberText(lo) << "–" << KgText(hi)
       << " the AMPC's design pole moves from " << TableNumberText(pole(ampc.at(lo)))
       << " to " << TableNumberText(pole(ampc.at(hi))) << " rad/s and the plant's from "
       << TableNumberText(pole(plant.at(lo))) << " to "
       << TableNumberText(pole(plant.at(hi))) << " rad/s. ";
  }
  double pole_shared = 0.0, pole_gain = 0.0;
  for (const Field& f :
       {Field{"pole", " rad/s", " rad/s", &LeanResponse::unstable_pole, false},
        Field{"input gain (errors in % of the plant's)", " %", " points",
              &LeanResponse::input_gain, true}}) {
    // Error of a model at ρ: |model − plant| (in % of the plant's for the gain).
    const auto error = [&](const LeanResponse& m, const LeanResponse& p) {
      const double e = std::abs(m.*f.member - p.*f.member);
      return f.relative ? 100.0 * e / std::abs(p.*f.member) : e;
    };
    double shared = std::numeric_limits<double>::infinity();
    double gain = -std::numeric_limits<double>::infinity();
    double at = lo, fixed_error = 0.0;
    for (const double rho : rhos) {
      const double ea = error(ampc.at(rho), plant.at(rho));
      const double em = error(mpc.at(rho), plant.at(rho));
      shared = std::min(shared, std::min(ea, em));
      if (em - ea > gain) {
        gain = em - ea;
        at = rho;
        fixed_error = em;
      }
    }
    md << "In the " << f.what << ", scheduling brings the design model ";
    if (gain > 0.0) {
      md << "at most " << TableNumberText(gain) << f.difference_unit
         << " closer to the plant than the fixed model (at ρ = " << KgText(at) << ": "
         << TableNumberText(100.0 * gain / fixed_error)
         << " % of the fixed model's error)";
    } else {
      md << "no closer to the plant than the fixed model at any ρ of the table";
    }
    md << ", while both design models stay at least " << TableNumberText(shared) << f.unit
       << " from it. ";
    if (!f.relative) {
      pole_shared = shared;
      pole_gain = gain;
    }
  }
  if (pole_gain > 0.0 && pole_shared > pole_gain) {
    md << "Most of the model error is common to the AMPC and the fixed MPC (in the pole, "
       << TableNumberText(pole_shared / pole_gain)
       << " times what scheduling corrects): the AMPC − MPC comparison can show only the "
          "share adaptation removes.\n";
  } else if (pole_gain > 0.0) {
    md << "In the pole, scheduling corrects at least the error both design models "
          "share.\n";
  } else {
    md << "Scheduling on ρ does not bring the design pole closer to the plant's here.\n";
  }
  return md.str();
}

}  // namespace

LeanResponse LeanResponseOf(const StateSpace& continuous, int output, int input) {
  const StateSpace& m = continuous;
  if (m.IsDiscrete()) {
    throw std::invalid_argument("LeanResponseOf: the model is discrete (ts = " +
                                NumberText(m.ts) + " s); expected a continuous one");
  }
  if (output < 0 || output >= m.ny() || input < 0 || input >= m.nu()) {
    throw std::invalid_argument("LeanResponseOf: output or input out of range");
  }
  LeanResponse r;
  const Eigen::VectorXcd poles =
      Eigen::EigenSolver<Eigen::MatrixXd>(m.A, false).eigenvalues();
  r.unstable_pole = -std::numeric_limits<double>::infinity();
  for (Eigen::Index i = 0; i < poles.size(); ++i) {
    r.unstable_pole = std::max(r.unstable_pole, poles(i).real());
  }
  r.input_gain = (m.C.row(output) * m.A * m.B.col(input))(0, 0);
  return r;
}

ModelErrorTable ComputeModelError(const StudyConfig& config) {
  ModelErrorTable t;
  const PlantParameters& nominal = config.plant;
  t.plant = config.scenario.plant;
  t.nominal_rho = nominal.rho();
  const ControllerSettings ampc = config.Settings("ampc_lqg");
  const ControllerSettings mpc = config.Settings("mpc_lqg");
  t.rho_grid = ampc.Numbers("rho_grid");
  std::vector<double> rhos = t.rho_grid;
  rhos.push_back(t.nominal_rho);
  for (const auto& [time, kg] : config.scenario.payload.points) {
    rhos.push_back(nominal.RhoFor(kg));
  }
  std::sort(rhos.begin(), rhos.end());
  for (const double rho : rhos) {
    // A ρ below the last link's mass has no physical payload: not a point of the table.
    if (nominal.PayloadFor(rho) < 0.0) continue;
    if (t.rhos.empty() || rho - t.rhos.back() > 1e-12 * std::max(1.0, rho)) {
      t.rhos.push_back(rho);
    }
  }
  bool with_ampc = ampc.Text("lpv_file").empty();
  bool with_mpc = mpc.Text("lpv_file").empty();
  if (!with_ampc) {
    t.notes.push_back("AMPC/LQG is designed on the LPV model file " +
                      ampc.Text("lpv_file") + ": its design model is not shown");
  }
  if (!with_mpc) {
    t.notes.push_back("the fixed MPC is designed on the LPV model file " +
                      mpc.Text("lpv_file") + ": its design model is not shown");
  }
  // A model that cannot be built on this plant (e.g. a grid point below the last link's
  // mass, servos too weak to hold the arm) is a note, not a failed study.
  const auto build = [&](const char* who, const std::vector<double>& grid, bool* with) {
    LpvModel model;
    if (!*with) return model;
    try {
      model = MakeMpcPredictionModel(nominal, grid);
    } catch (const std::exception& e) {
      t.notes.push_back(std::string(who) +
                        "'s design model cannot be built on this plant: " + e.what());
      *with = false;
    }
    return model;
  };
  const LpvModel scheduled = build("AMPC/LQG", t.rho_grid, &with_ampc);
  const LpvModel fixed = build("the fixed MPC", {t.nominal_rho}, &with_mpc);
  const PlantFidelity fidelity = ParsePlantFidelity(config.scenario.plant);
  for (const double rho : t.rhos) {
    PlantParameters p = nominal;
    p.payload = std::max(0.0, nominal.PayloadFor(rho));
    try {
      const RobotLinearization lin = LinearizeUpright(fidelity, p, config.scenario.ts);
      t.rows.push_back(
          {kPlantModel, rho, LeanResponseOf(lin.continuous, kThetaCogOutput)});
    } catch (const std::exception& e) {
      t.notes.push_back("the plant at ρ = " + NumberText(rho) +
                        " kg has no upright linearization: " + e.what());
    }
    if (with_ampc) {
      t.rows.push_back({kAmpcDesignModel, rho,
                        LeanResponseOf(scheduled.At(rho, Extrapolation::kClamp), 0)});
    }
    if (with_mpc) {
      t.rows.push_back({kMpcDesignModel, rho,
                        LeanResponseOf(fixed.At(rho, Extrapolation::kClamp), 0)});
    }
  }
  return t;
}

std::string ModelErrorCsv(const ModelErrorTable& table) {
  std::string csv =
      CsvLine({"model", "rho_kg", "unstable_pole_rad_s", "input_gain"}) + "\n";
  for (const ModelErrorRow& r : table.rows) {
    csv += CsvLine({r.model, NumberText(r.rho_kg), NumberText(r.lean.unstable_pole),
                    NumberText(r.lean.input_gain)}) +
           "\n";
  }
  return csv;
}

std::string ModelErrorMarkdown(const ModelErrorTable& t) {
  std::ostringstream md;
  md << "\n## What adaptation can gain: design models against the plant\n\n";
  md << "The lean dynamics each model predicts, linearized at upright (θ_cog = 0) for "
        "each ρ = m_last + m_p: the unstable pole p (rad/s, the largest real part of "
        "the continuous model's poles) and the input gain b = ∂θ̈_cog/∂τ_w (rad/s² per "
        "N·m, the high-frequency gain of the θ_cog channel). AMPC design: the virtual "
        "pendulum "
        "scheduled on rho_grid "
     << NumberListText(t.rho_grid)
     << " kg (interpolated between, its end model outside); MPC design: the same "
        "pendulum at the nominal ρ = "
     << KgText(t.nominal_rho) << " alone; plant: the " << t.plant
     << " plant linearized at its upright equilibrium with that payload, output θ_cog. "
        "The nominal plant (the numbers are in model_error.csv; docs/paper-study.md, "
        "\"Model error\").\n\n";
  const auto plant = ModelColumn(t, kPlantModel), ampc = ModelColumn(t, kAmpcDesignModel),
             mpc = ModelColumn(t, kMpcDesignModel);
  md << "| ρ (kg) | p plant | p AMPC design | p MPC design | b plant | b AMPC design | b "
        "MPC design |\n|---|---|---|---|---|---|---|\n";
  const auto cell = [](const std::map<double, LeanResponse>& c, double rho,
                       double LeanResponse::*m) {
    const auto it = c.find(rho);
    return it == c.end() ? std::string("—") : TableNumberText(it->second.*m);
  };
  for (const double rho : t.rhos) {
    md << "| " << TableNumberText(rho);
    for (double LeanResponse::*m :
         {&LeanResponse::unstable_pole, &LeanResponse::input_gain}) {
      for (const auto* c : {&plant, &ampc, &mpc}) md << " | " << cell(*c, rho, m);
    }
    md << " |\n";
  }
  for (const std::string& n : t.notes) md << "\n" << n << ".\n";
  const std::string meaning = AdaptationReading(t);
  if (!meaning.empty()) md << "\n" << meaning;
  return md.str();
}

}  // namespace ampc
