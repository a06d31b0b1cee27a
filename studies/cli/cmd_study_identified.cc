// `ampc study identified`: identification closes the loop. Excitation experiments on a
// plant fidelity (what `ampc simulate --excitation` runs), grey- and black-box LPV
// models from the log (what `ampc identify` fits), the analytic models (what `ampc
// linearize` writes), and the AMPC cascade on the `paper` scenario with each model, in
// one report.

#include <algorithm>
#include <cmath>
#include <complex>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <memory>
#include <sstream>
#include <string>
#include <vector>

#include "ampc/common/input_error.h"
#include "ampc/common/number_text.h"
#include "ampc/core/systems/lpv_file.h"
#include "ampc/identification/identify_log.h"
#include "ampc/identification/log_data.h"
#include "ampc/models/cog.h"
#include "ampc/models/robot_linearization.h"
#include "ampc/studies/cli/commands_internal.h"
#include "ampc/studies/engine/interrupt.h"
#include "ampc/studies/engine/output_file.h"
#include "ampc/studies/engine/study_engine.h"
#include "ampc/studies/engine/study_output.h"
#include "ampc/studies/engine/trace_csv.h"
#include "ampc/studies/experiments/excitation_experiment.h"
#include "ampc/studies/report/report.h"

namespace ampc::cli {
namespace {

namespace fs = std::filesystem;

struct IdentifiedStudyOptions {
  std::string config;
  std::string plant = "rigid";
  std::vector<double> payloads = {0.0, 0.1, 0.2};
  double duration = 60.0;  // per payload, s
  std::string excitation = "prbs";
  double amplitude = 2.0;
  std::vector<double> band = {0.05, 5.0};
  std::uint64_t seed = 1;
  std::string stabilizer = "lqg_lqg";
  int order = 2;
  std::string out;
  bool quiet = false;
  bool no_figures = false;
};

// `v` as it reads with `digits` significant digits (a sum such as 0.2 + 0.1 kg is
// 0.3 kg, as the report and the model files show it, not 0.30000000000000004).
double AsWritten(double v, int digits) { return std::stod(SignificantText(v, digits)); }

// The sample time of the experiment and of the analytic models, s (the defaults of
// `ampc simulate` and `ampc linearize`).
constexpr double kExperimentTs = 0.01;
// The horizon of the k-step validation, samples (`ampc identify`'s default).
constexpr int kKSteps = 20;

// `ampc identify --model MODEL --output OUTPUTS --order ORDER --order-scan SCAN` with
// its other defaults: the log's input u and payload column (rho = mass of the last link +
// payload, here 0.2 kg), 30 % of each segment held out, the grey box's wheel radius and
// gravity the toolkit robot's.
LogIdentification Identify(const std::string& path, IdentifiedModelKind model,
                           const std::vector<std::string>& outputs, int order,
                           int order_scan) {
  LogColumns columns;
  columns.outputs = outputs;
  const LogData log = ReadLogCsv(path, columns);
  IdentifyLogOptions options;
  options.model = model;
  options.settings.fit.order = order;
  options.k_steps = kKSteps;
  options.order_scan = order_scan;
  options.checkpoint = [] { ThrowIfInterrupted(); };
  const PlantParameters robot;
  options.greybox.initial.wheel_radius = robot.wheel_radius;
  options.greybox.initial.gravity = robot.gravity;
  options.greybox.max_iterations = options.settings.fit.max_iterations;
  return IdentifyLog(log, options);
}

std::string Join(const std::vector<double>& v) {
  std::string s;
  for (double x : v) {
    if (!s.empty()) s += ',';
    s += SignificantText(x, 10);
  }
  return s;
}

// The unstable pole (rad/s) of a point: ln|z|/ts of the discrete model's eigenvalue of
// largest modulus outside the unit circle, or the continuous model's largest real part.
double UnstablePole(const LpvFilePoint& p, double ts) {
  double best = 0.0;
  if (p.discrete) {
    const Eigen::VectorXcd z = p.discrete->A.eigenvalues();
    for (const auto& l : z) {
      if (std::abs(l) > 1.0) best = std::max(best, std::log(std::abs(l)) / ts);
    }
    return best;
  }
  const Eigen::VectorXcd s = p.continuous->A.eigenvalues();
  for (const auto& l : s) best = std::max(best, l.real());
  return best;
}

std::string Fit(const LpvFilePoint& p, const std::string& key) {
  const auto it = p.fit.find(key);
  return it == p.fit.end() ? "–" : SignificantText(it->second, 5);
}

int RunIdentifiedStudy(const IdentifiedStudyOptions& o) {
  if (o.plant == "pendulum") {
    throw InputError("", "--plant", "the experiments run on the full or rigid plant");
  }
  if (!(std::isfinite(o.duration) && o.duration > 0.0)) {
    throw InputError("", "--duration", "must be > 0 s");
  }
  StudyConfig config = o.config.empty() ? StudyConfig{} : LoadStudyConfig(o.config);
  // Written whole or not at all: a staging folder replaces OUT when every file is there
  // (a new run never mixes with an old one; a failed one leaves it as it was).
  OutputFolder folder(o.out, {"experiment.csv", "lpv_analytic.yaml", "lpv_rigid.yaml",
                              "lpv_full.yaml", "lpv_greybox.yaml", "lpv_blackbox.yaml",
                              "validation_greybox.csv", "validation_blackbox.csv",
                              "traces", "figures", "metrics.json", "report.md"});
  const fs::path dir = folder.staging();
  fs::create_directories(dir / "traces");
  const auto step = [&](const std::string& what) {
    Note(o.quiet, "study identified: " + what);
  };

  // 1. The experiment: the stabilised loop with the excitation on the torque, the
  //    payload stepped through its values, on the scenario's reference and noise.
  const std::string log = (dir / "experiment.csv").string();
  const double total = AsWritten(o.duration * static_cast<double>(o.payloads.size()), 12);
  step("experiment on the " + o.plant + " plant (" + SignificantText(total, 6) + " s)");
  {
    const ControllerSettings stabilizer = config.Settings([&] {
      const auto row = GetController(o.stabilizer, "--stabilizer");
      RequireCascadeController(*row, "", "--stabilizer");
      return row->name;
    }());
    const double samples = total / kExperimentTs;
    const long n = std::lround(samples);
    if (n < 1 || std::abs(samples - static_cast<double>(n)) > 1e-6) {
      throw InputError("", "--duration",
                       "must be a positive multiple of the sample time " +
                           std::to_string(kExperimentTs) + " s");
    }
    Scenario s = config.scenario;
    s.plant = o.plant;
    s.duration = total;
    s.ts = kExperimentTs;
    try {
      s.payload = PayloadSteps(o.payloads, total);
    } catch (const std::invalid_argument& e) {
      throw InputError("", "--payloads", e.what());
    }
    if (o.band.size() != 2) throw InputError("", "--band", "expects F_LOW,F_HIGH in Hz");
    ExcitationExperiment excitation;
    excitation.torque.kind = ParseExcitationKind(o.excitation);
    excitation.torque.amplitude = o.amplitude;
    excitation.torque.f_low = o.band[0];
    excitation.torque.f_high = o.band[1];
    excitation.torque.seed = o.seed;
    try {
      excitation.torque.Validate(kExperimentTs);
    } catch (const std::invalid_argument& e) {
      const std::string what = e.what();  // "FIELD: problem"
      throw InputError("", what.rfind("amplitude", 0) == 0 ? "--amplitude" : "--band",
                       what.substr(what.find(": ") + 2));
    }
    try {
      s.Validate();
    } catch (const std::invalid_argument& e) {
      throw InputError("", "--duration/--payloads", e.what());
    }
    const ClosedLoopResult run =
        RunExcitationExperiment(stabilizer, s, config.plant, excitation);
    if (run.metrics.fell) {
      Note(o.quiet, "study identified: the robot fell (|theta_cog| > 60 deg) at t = " +
                        SignificantText(run.metrics.fell_at.value_or(0.0), 6) +
                        " s in the experiment; its log ends there");
    }
    const Trace trace = ClosedLoopTrace(run);
    WriteFileAtomically(log, [&trace](std::ostream& out) { WriteTraceCsv(out, trace); });
  }

  // 2. The models: analytic (the pendulum the AMPC is designed on, and the plant's own
  //    linearization for reference) on the toolkit robot's parameters, grey box and
  //    black box from the log.
  std::vector<double> rho;
  for (double p : o.payloads) rho.push_back(AsWritten(config.plant.RhoFor(p), 10));
  const std::string analytic = (dir / "lpv_analytic.yaml").string();
  const std::string truth = (dir / ("lpv_" + o.plant + ".yaml")).string();
  const std::string grey = (dir / "lpv_greybox.yaml").string();
  const std::string black = (dir / "lpv_blackbox.yaml").string();
  std::vector<double> sorted = rho;
  std::sort(sorted.begin(), sorted.end());
  const PlantParameters robot;
  CheckRhoGridOption(sorted, robot);
  const auto write_lpv = [](const std::string& path, const LpvFile& file) {
    WriteFileAtomically(path, [&file](std::ostream& out) { WriteLpvFile(out, file); });
  };
  write_lpv(analytic,
            RobotLpvFile(PlantFidelity::kPendulum, robot, sorted, kExperimentTs));
  write_lpv(truth,
            RobotLpvFile(ParsePlantFidelity(o.plant), robot, sorted, kExperimentTs));
  step("grey-box identification");
  {
    const LogIdentification id =
        Identify(log, IdentifiedModelKind::kGreyBox, {"x_meas", "theta_meas"}, 2, 0);
    write_lpv(grey, id.file);
    WriteFileAtomically((dir / "validation_greybox.csv").string(),
                        [&](std::ostream& out) { WriteValidationCsv(out, id); });
    std::cout << IdentifyReport(id, kKSteps) << "Wrote " << grey << "\n";
  }
  step("black-box identification");
  {
    const LogIdentification id =
        Identify(log, IdentifiedModelKind::kBlackBox, {"theta_meas"}, o.order, 4);
    write_lpv(black, id.file);
    WriteFileAtomically((dir / "validation_blackbox.csv").string(),
                        [&](std::ostream& out) { WriteValidationCsv(out, id); });
    WriteFileAtomically((dir / "order_scan.csv").string(), [&](std::ostream& out) {
      WriteOrderScanCsv(out, id.order_scan, kKSteps);
    });
    std::cout << IdentifyReport(id, kKSteps) << "Wrote " << black << "\n";
  }

  // 3. The AMPC on the paper scenario with each model; the cascades designed on the
  //    pendulum's physical parameters (LQG/LQG, FBL/LQG) on the analytic and on the
  //    grey-box pendulum.
  struct Variant {
    std::string name, controller, label, file;
  };
  const std::vector<Variant> variants = {
      {"ampc_analytic", "ampc_lqg", "analytic (pendulum, as designed)", ""},
      {"ampc_greybox", "ampc_lqg", "grey box (identified)", grey},
      {"ampc_blackbox", "ampc_lqg", "black box (identified)", black},
      {"lqg_analytic", "lqg_lqg", "analytic (pendulum, as designed)", ""},
      {"lqg_greybox", "lqg_lqg", "grey box (identified)", grey},
      {"fbl_analytic", "fbl_lqg", "analytic (pendulum, as designed)", ""},
      {"fbl_greybox", "fbl_lqg", "grey box (identified)", grey}};
  std::vector<StudyRun> runs;
  for (const Variant& v : variants) {
    ControllerSettings s = config.Settings(v.controller);
    if (!v.file.empty()) s.SetText("lpv_file", v.file);
    step(v.controller + " on the " + v.label + " model, paper scenario");
    runs.push_back(
        {v.name, RunController(s, config.scenario, config.plant, config.integration)});
    const Trace trace = ClosedLoopTrace(runs.back().result);
    WriteFileAtomically((dir / "traces" / (v.name + ".csv")).string(),
                        [&trace](std::ostream& out) { WriteTraceCsv(out, trace); });
  }
  WriteFileAtomically((dir / "metrics.json").string(), [&](std::ostream& out) {
    out << MetricsJson(config.scenario, runs);
  });

  // 4. The report.
  const LpvFile fa = ReadLpvFile(analytic), ft = ReadLpvFile(truth),
                fg = ReadLpvFile(grey), fb = ReadLpvFile(black);
  std::ostringstream r;
  r << "# Identified LPV models and the AMPC on them\n\n"
    << "Experiment: `ampc simulate --plant " << o.plant << " --controller "
    << o.stabilizer << "`, " << o.excitation << " on the torque (±"
    << SignificantText(o.amplitude, 6) << " N·m, " << SignificantText(o.band[0], 6) << "–"
    << SignificantText(o.band[1], 6) << " Hz, seed " << o.seed
    << "), payload stepped through " << Join(o.payloads) << " kg ("
    << SignificantText(o.duration, 6)
    << " s each), sensor noise of the scenario: `experiment.csv`. Models: "
    << "`lpv_greybox.yaml` (`ampc identify --model greybox`, outputs x_meas, "
       "theta_meas), "
    << "`lpv_blackbox.yaml` (`--model blackbox --order " << o.order
    << "`, output theta_meas), `lpv_analytic.yaml` (the pendulum the AMPC is designed "
       "on), "
    << "`lpv_" << o.plant << ".yaml` (the " << o.plant
    << " plant's own linearization).\n\n"
    << "## Unstable pole (rad/s)\n\n| rho (kg) | " << o.plant
    << " plant | analytic pendulum | grey box | black box |\n|---|---|---|---|---|\n";
  for (std::size_t i = 0; i < ft.points.size(); ++i) {
    const double rr = ft.points[i].rho;
    const auto at = [rr](const LpvFile& f, double ts) -> std::string {
      for (const LpvFilePoint& p : f.points) {
        if (std::abs(p.rho - rr) < 1e-9) return SignificantText(UnstablePole(p, ts), 5);
      }
      return "–";
    };
    r << "| " << SignificantText(rr, 6) << " | " << at(ft, ft.ts) << " | "
      << at(fa, fa.ts) << " | " << at(fg, fg.ts) << " | " << at(fb, fb.ts) << " |\n";
  }
  r << "\n## Grey-box identifiable combinations (95 % interval half-width)\n\n"
    << "The plant's values follow from its parameters (locked arm: J = I_cog + m_cog "
       "l_cog², m l = m_cog l_cog, M_t = M_e + m_cog). The intervals are "
       "`ceres::Covariance` of the physical parameters, conditional on the predictor "
       "gain "
       "and the initial states (held fixed), scaled by the residual variance: they "
       "measure "
       "what the sensor noise leaves uncertain, not the bias of a linear pendulum fitted "
       "to closed-loop data of the nonlinear plant, so the plant's value can lie outside "
       "them.\n\n"
    << "| rho (kg) | equivalent length J/(m l) (m) | plant (estimate off by) | coupling "
       "m l/M_t (m) | plant (off by) | M_t (kg) | m l (kg·m) | J (kg·m²) | b_x (N·s/m) "
       "|\n"
       "|---|---|---|---|---|---|---|---|---|\n";
  for (const LpvFilePoint& p : fg.points) {
    const auto q = [&p](const std::string& k) {
      const auto v = p.fit.find(k), s = p.fit.find(k + ".std");
      if (v == p.fit.end()) return std::string("–");
      return SignificantText(v->second, 5) +
             (s == p.fit.end() ? "" : " ± " + SignificantText(1.96 * s->second, 2));
    };
    PlantParameters plant = config.plant;
    plant.payload = plant.PayloadFor(p.rho);
    const CenterOfGravity<double> cog = LockedArmCenterOfGravity(plant);
    const double ml = cog.mass * cog.length;
    const double length = (cog.inertia + ml * cog.length) / ml;
    const double coupling = ml / (plant.effective_base_mass() + cog.mass);
    const auto versus = [&p](const std::string& k, double truth) {
      const auto v = p.fit.find(k);
      if (v == p.fit.end()) return SignificantText(truth, 5);
      return SignificantText(truth, 5) + " (" +
             SignificantText(100.0 * (v->second / truth - 1.0), 2) + " %)";
    };
    r << "| " << SignificantText(p.rho, 6) << " | " << q("equivalent_length") << " | "
      << versus("equivalent_length", length) << " | " << q("coupling") << " | "
      << versus("coupling", coupling) << " | " << q("total_mass") << " | "
      << q("mass_length") << " | " << q("inertia") << " | " << q("friction") << " |\n";
  }
  r << "\n## Validation on the held-out 30 % of each segment\n\n"
    << "| model | rho (kg) | output | one-step fit % | 20-step fit % | white residuals "
       "|\n|---|---|---|---|---|---|\n";
  for (const auto& [label, f] :
       {std::pair<std::string, const LpvFile*>{"grey box", &fg}, {"black box", &fb}}) {
    for (const LpvFilePoint& p : f->points) {
      for (const std::string& out : f->outputs) {
        const std::string w = Fit(p, out + ".validation.white");
        r << "| " << label << " | " << SignificantText(p.rho, 6) << " | " << out << " | "
          << Fit(p, out + ".validation.one_step_fit") << " | "
          << Fit(p, out + ".validation.k_step_fit") << " | "
          << (w == "1"   ? "yes"
              : w == "0" ? "no"
                         : "–")
          << " |\n";
      }
    }
  }
  r << "\n## The cascades on the `paper` scenario (" << config.scenario.plant
    << " plant)\n\nThe AMPC predicts with each LPV model; LQG/LQG and FBL/LQG design "
       "their lean loop on the analytic pendulum or on the grey-box one (its identified "
       "M_t, m l and J at the nominal payload; `lqg_lqg: {lpv_file: ...}`).\n\n"
       "| cascade | model | IAE_x (m·s) | IAE_x vs analytic | IAE_theta "
       "(rad·s) | ISCI | fell |\n|---|---|---|---|---|---|---|\n";
  for (std::size_t i = 0; i < runs.size(); ++i) {
    const RunMetrics& m = runs[i].result.metrics;
    std::size_t b = 0;  // the first (analytic) run of the same cascade
    while (variants[b].controller != variants[i].controller) ++b;
    const double base = runs[b].result.metrics.iae_x;
    r << "| " << ControllerLabel(variants[i].controller) << " | " << variants[i].label
      << " | " << SignificantText(m.iae_x, 5) << " | "
      << SignificantText(100.0 * (m.iae_x / base - 1.0), 3) << " % | "
      << SignificantText(m.iae_theta, 5) << " | " << SignificantText(m.isci, 5) << " | "
      << (m.fell ? "yes, at " + SignificantText(m.fell_at.value_or(0.0), 6) + " s" : "no")
      << " |\n";
  }
  if (!o.no_figures) {  // measured against predicted on the held-out data
    step("figures");
    r << "\n## Held-out data: measured against predicted\n\n";
    for (const std::string& f :
         RunFigureScript("plot_validation.py", {dir.string(), "greybox", "blackbox"})) {
      const std::string name = fs::relative(f, dir).string();
      r << "![" << name << "](" << name << ")\n\n";
    }
    r << "## Black-box order selection\n\n";
    for (const std::string& f : RunFigureScript(
             "plot_order_scan.py", {(dir / "order_scan.csv").string(),
                                    (dir / "figures" / "order_scan.png").string()})) {
      const std::string name = fs::relative(f, dir).string();
      r << "![" << name << "](" << name << ")\n\n";
    }
  }
  r << "\nTraces: `traces/NAME.csv`; metrics: `metrics.json`; held-out predictions: "
       "`validation_greybox.csv`, `validation_blackbox.csv`; black-box order scan: "
       "`order_scan.csv`.\n";
  WriteFileAtomically((dir / "report.md").string(),
                      [&r](std::ostream& out) { out << r.str(); });
  folder.Publish();
  std::cout << r.str() << "report: " << (fs::path(o.out) / "report.md").string() << "\n";
  return 0;
}

}  // namespace

void AddIdentifiedStudyCommand(CLI::App* study, Action* action) {
  const auto [sub, o] = AddCommand(
      *study, action, "identified",
      "Excitation experiments on a plant fidelity, grey- and black-box LPV models "
      "identified from them, and the AMPC cascade on the paper scenario with each model "
      "beside the analytic one",
      &RunIdentifiedStudy);
  AddConfigOption(sub, &o->config,
                  "Study configuration (YAML): scenario, plant and controller sections");
  sub->add_option("--plant", o->plant, "Plant fidelity of the experiments")
      ->capture_default_str()
      ->check(CLI::IsMember({"full", "rigid"}));
  sub->add_option("--payloads", o->payloads, "Payloads stepped through, kg")
      ->capture_default_str()
      ->delimiter(',');
  sub->add_option("--duration", o->duration, "Experiment time per payload, s")
      ->capture_default_str();
  sub->add_option("--excitation", o->excitation, "prbs or multisine on the torque")
      ->capture_default_str()
      ->check(CLI::IsMember({"prbs", "multisine"}));
  sub->add_option("--amplitude", o->amplitude, "Excitation peak, N*m")
      ->capture_default_str();
  sub->add_option("--band", o->band, "Excitation band F_LOW,F_HIGH, Hz")
      ->capture_default_str()
      ->delimiter(',');
  sub->add_option("--seed", o->seed, "Excitation seed")->capture_default_str();
  sub->add_option("--stabilizer", o->stabilizer,
                  "Controller that stabilises the experiment's loop")
      ->capture_default_str();
  sub->add_option("--order", o->order, "Black-box model order")
      ->capture_default_str()
      ->check(CLI::Range(1, 10));
  AddOutOption(sub, &o->out, "Output folder");
  AddQuietFlag(sub, &o->quiet);
  sub->add_flag("--no-figures", o->no_figures,
                "Do not render the held-out validation figures");
}

}  // namespace ampc::cli
