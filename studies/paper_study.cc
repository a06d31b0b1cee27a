#include "ampc/studies/paper_study.h"

#include <cstdio>
#include <cstdlib>
#include <iostream>
#include <sstream>
#include <stdexcept>

#include "ampc/core/fbl_cascade.h"
#include "ampc/core/lqg_cascade.h"
#include "ampc/core/mpc_cascade.h"
#include "ampc/core/pid_cascade.h"
#include "ampc/models/cog.h"
#include "ampc/models/robot_linearization.h"
#include "ampc/studies/output_file.h"
#include "ampc/studies/trace_csv.h"

namespace ampc {

namespace {

LqgLoopSettings WithLimit(LqgLoopSettings s, double limit) {
  s.output_limit = limit;
  return s;
}

}  // namespace

Trace ClosedLoopTrace(const ClosedLoopResult& run) {
  bool with_qp = false;
  for (const ClosedLoopRow& r : run.rows) with_qp = with_qp || r.controller.has_qp;
  Trace trace;
  trace.num_links = 4;
  trace.extra_columns = {"x_ref", "theta_ref", "x_meas", "theta_meas"};
  if (with_qp) {
    for (const char* c :
         {"qp_status", "qp_iterations", "qp_time_us", "mpc_cost", "slack", "fallback"}) {
      trace.extra_columns.emplace_back(c);
    }
  }
  trace.rows.reserve(run.rows.size());
  for (const ClosedLoopRow& r : run.rows) {
    TraceRow row;
    row.t = r.t;
    row.q.resize(5);
    row.qd.resize(5);
    row.q(0) = r.x;
    row.qd(0) = r.x_dot;
    for (int i = 0; i < 4; ++i) {
      row.q(1 + i) = r.q[i];
      row.qd(1 + i) = r.qd[i];
    }
    row.theta_cog = r.theta_cog;
    row.payload = r.payload;
    row.u = r.u;
    row.extra = {r.x_ref, r.theta_ref, r.x_meas, r.theta_meas};
    if (with_qp) {
      row.extra.push_back(static_cast<double>(r.controller.qp_status));
      row.extra.push_back(r.controller.qp_iterations);
      row.extra.push_back(r.controller.qp_time_us);
      row.extra.push_back(r.controller.cost);
      row.extra.push_back(r.controller.slack);
      row.extra.push_back(r.controller.fallback ? 1.0 : 0.0);
    }
    trace.rows.push_back(std::move(row));
  }
  return trace;
}

namespace {

// Finds a python3 with matplotlib: $AMPC_PYTHON, then Debian's /usr/bin/python3.
std::string PythonCommand() {
  if (const char* env = std::getenv("AMPC_PYTHON"); env != nullptr && *env != '\0')
    return env;
  return "/usr/bin/python3";
}

std::vector<std::string> RenderFigures(const std::filesystem::path& out_dir) {
  const std::filesystem::path script =
      std::filesystem::path(AMPC_SOURCE_DIR) / "scripts" / "plot_study.py";
  const std::string cmd =
      PythonCommand() + " '" + script.string() + "' '" + out_dir.string() + "' 2>&1";
  std::vector<std::string> figures;
  FILE* pipe = popen(cmd.c_str(), "r");
  if (pipe == nullptr) throw std::runtime_error("cannot run " + cmd);
  std::string out;
  char buf[4096];
  while (std::size_t n = fread(buf, 1, sizeof buf, pipe)) out.append(buf, n);
  const int status = pclose(pipe);
  if (status != 0) {
    throw std::runtime_error("figure script failed (" + script.string() + "): " + out);
  }
  std::istringstream lines(out);
  for (std::string line; std::getline(lines, line);) {
    if (line.empty()) continue;
    figures.push_back(std::filesystem::relative(line, out_dir).string());
  }
  return figures;
}

}  // namespace

DesignModels MakeDesignModels(const PlantParameters& params) {
  const CenterOfGravity<double> cog = LockedArmCenterOfGravity(params);
  DesignModels d;
  d.pendulum.cart_mass = params.effective_base_mass();
  d.pendulum.mass = cog.mass;
  d.pendulum.length = cog.length;
  d.pendulum.wheel_radius = params.wheel_radius;
  d.pendulum.gravity = params.gravity;
  d.inner = LinearLeanModel(d.pendulum);
  Eigen::MatrixXd a(2, 2), b(2, 1), c(1, 2);
  a << 0.0, 1.0, 0.0, 0.0;
  b << 0.0, params.gravity;
  c << 1.0, 0.0;
  d.outer = MakeStateSpace(a, b, c);
  return d;
}

LpvModel MakeMpcPredictionModel(const PlantParameters& params,
                                const std::vector<double>& rho_grid) {
  const RobotLpvGrid grid = BuildLpvGrid(PlantFidelity::kPendulum, params, rho_grid);
  std::vector<LpvPoint> points;
  for (const LpvPoint& pt : grid.continuous.points()) {
    const StateSpace& c = pt.model;
    Eigen::MatrixXd b(c.nx(), 2);
    b << c.B, c.B;  // the unmeasured disturbance enters like the torque
    points.push_back(
        {pt.rho,
         MakeStateSpace(c.A, b, c.C.row(kThetaCogOutput), Eigen::MatrixXd::Zero(1, 2)),
         pt.x_op,
         {}});
  }
  return LpvModel(grid.continuous.parameter_name(), std::move(points));
}

std::unique_ptr<CascadeController> MakeStudyController(const std::string& name,
                                                       const StudyConfig& config,
                                                       const PlantParameters& params) {
  const DesignModels design = MakeDesignModels(params);
  const double ts = config.scenario.ts;
  const double torque_limit = config.scenario.torque_limit;
  if (name == "pid_pid") {
    PidCascadeSettings s = config.pid_pid;
    s.ts = ts;
    s.torque_limit = torque_limit;
    return std::make_unique<PidCascade>(s);
  }
  if (name == "lqg_lqg") {
    LqgCascadeSettings s;
    s.inner_model = design.inner;
    s.outer_model = design.outer;
    s.inner = WithLimit(config.lqg_lqg.inner, torque_limit);
    s.outer = WithLimit(config.lqg_lqg.outer, config.lqg_lqg.theta_ref_limit);
    s.ts = ts;
    return std::make_unique<LqgCascade>(s);
  }
  if (name == "fbl_lqg") {
    FblCascadeSettings s;
    s.pendulum = design.pendulum;
    s.k = config.fbl_lqg.k;
    s.alpha = config.fbl_lqg.alpha;
    s.qn = config.fbl_lqg.qn;
    s.rn = config.fbl_lqg.rn;
    s.outer_model = design.outer;
    s.outer = WithLimit(config.fbl_lqg.outer, config.fbl_lqg.theta_ref_limit);
    s.torque_limit = torque_limit;
    s.ts = ts;
    return std::make_unique<FblCascade>(s);
  }
  if (name == "ampc_lqg" || name == "mpc_lqg") {
    const MpcStudySettings& c = name == "ampc_lqg" ? config.ampc_lqg : config.mpc_lqg;
    MpcCascadeSettings s;
    s.name = name;
    s.model = MakeMpcPredictionModel(
        params, name == "ampc_lqg" ? c.rho_grid : std::vector<double>{params.rho()});
    AdaptiveMpcSettings& m = s.mpc;
    m = AdaptiveMpcSettings::PaperTable8();
    m.mpc.prediction_horizon = c.prediction_horizon;
    m.mpc.control_horizon = c.control_horizon;
    m.mpc.output_weight = Eigen::MatrixXd::Constant(1, 1, c.output_weight);
    m.mpc.input_weight = Eigen::MatrixXd::Constant(1, 1, c.input_weight);
    m.mpc.input_rate_weight = Eigen::MatrixXd::Constant(1, 1, c.input_rate_weight);
    m.mpc.y_min = Eigen::VectorXd::Constant(1, -c.theta_bound);
    m.mpc.y_max = Eigen::VectorXd::Constant(1, c.theta_bound);
    m.mpc.y_min_soft = {true};
    m.mpc.y_max_soft = {true};
    m.mpc.slack_weight = c.slack_weight;
    m.disturbance_inputs = {1};
    m.state_noise = Eigen::MatrixXd::Identity(4, 4) * c.state_noise;
    m.disturbance_noise = Eigen::MatrixXd::Constant(1, 1, c.disturbance_noise);
    m.measurement_noise = Eigen::MatrixXd::Constant(1, 1, c.measurement_noise);
    m.solver.backend = c.backend;
    m.solver.qp.eps_abs = c.qp_tolerance;
    m.solver.formulation =
        c.formulation == "sparse" ? MpcFormulation::kSparse : MpcFormulation::kCondensed;
    s.outer_model = design.outer;
    s.outer = WithLimit(c.outer, c.theta_ref_limit);
    s.torque_limit = torque_limit;
    s.ts = ts;
    return std::make_unique<MpcCascade>(s);
  }
  throw std::invalid_argument("controller '" + name + "' is not available");
}

std::vector<StudyRun> RunStudy(const StudyConfig& config, const StudyOptions& options) {
  const PlantParameters params;
  std::vector<StudyRun> runs;
  for (const std::string& name : config.controllers) {
    std::unique_ptr<CascadeController> controller =
        MakeStudyController(name, config, params);
    const ClosedLoopResult result = RunClosedLoop(params, config.scenario, *controller);
    const Trace trace = ClosedLoopTrace(result);
    WriteFileAtomically(options.out_dir / "traces" / (name + ".csv"),
                        [&](std::ostream& out) { WriteTraceCsv(out, trace); });
    runs.push_back({name, result.metrics, result.wall_time_s});
    if (options.progress) {
      std::cerr << "ampc study: " << name << " done in " << result.wall_time_s << " s"
                << (result.metrics.fell ? " (fell)" : "") << "\n";
    }
  }
  WriteFileAtomically(options.out_dir / "metrics.json", [&](std::ostream& out) {
    out << MetricsJson(config.scenario, runs);
  });
  WriteFileAtomically(options.out_dir / "timing.json",
                      [&](std::ostream& out) { out << TimingJson(runs); });
  std::vector<std::string> figures;
  if (options.figures) figures = RenderFigures(options.out_dir);
  WriteFileAtomically(options.out_dir / "report.md", [&](std::ostream& out) {
    out << ReportMarkdown(config.scenario, config.source, runs, figures);
  });
  return runs;
}

}  // namespace ampc
