#include "ampc/studies/benchmarks/mpc_scaling.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <exception>
#include <fstream>
#include <iomanip>
#include <map>
#include <memory>
#include <sstream>
#include <stdexcept>
#include <thread>
#include <utility>

#include <nlohmann/json.hpp>

#include "ampc/common/input_error.h"
#include "ampc/common/limits.h"
#include "ampc/common/number_text.h"
#include "ampc/core/systems/discretize.h"
#include "ampc/studies/benchmarks/qp_bench.h"
#include "ampc/studies/engine/interrupt.h"

namespace ampc {

namespace {

std::string IpmEngineName(IpmEngine engine) { return std::string(to_string(engine)); }

std::string CpuModel() {
  std::ifstream in("/proc/cpuinfo");
  std::string line;
  while (std::getline(in, line)) {
    if (line.rfind("model name", 0) == 0) {
      const auto colon = line.find(':');
      if (colon != std::string::npos) {
        std::string model = line.substr(colon + 1);
        model.erase(0, model.find_first_not_of(" \t"));
        return model;
      }
    }
  }
  return "unknown";
}

void CheckList(const char* option, const std::vector<int>& values, bool even, int most) {
  if (values.empty()) throw InputError(option, "", "needs at least one value");
  for (int v : values) {
    if (v < (even ? 2 : 1) || (even && v % 2 != 0)) {
      throw InputError(
          option, std::to_string(v),
          even ? "must be an even number ≥ 2 (nx = 2 · masses)" : "must be ≥ 1");
    }
    if (v > most) {
      throw InputError(option, std::to_string(v),
                       "must be ≤ " + std::to_string(most) + " (the size limit)");
    }
  }
}

// The repeat rule of MpcScalingOptions::min_repeats after `runs` runs taking `spent` s:
// enough of them, or the time limit reached.
bool RepeatsDone(const MpcScalingOptions& options, int runs, double spent) {
  return spent >= options.time_limit_s ||
         (runs >= options.min_repeats && spent >= options.min_time_s);
}

// One timed configuration, with the plan of its last run when it solved.
struct ScalingRun {
  MpcScalingRecord record;
  Eigen::MatrixXd u;  // planned inputs, empty unless solved
};

ScalingRun RunOne(const MpcScalingOptions& options, const MpcQpBuilder& builder,
                  const std::string& backend, bool ipm, IpmEngine engine) {
  ScalingRun run;
  MpcScalingRecord& rec = run.record;
  rec.backend = backend;
  rec.formulation = std::string(to_string(builder.formulation()));
  rec.engine = ipm ? IpmEngineName(engine) : "";
  const QpProblem& qp = builder.qp();
  rec.n = qp.n();
  rec.m = qp.m();
  QpSettings settings;
  settings.eps_abs = options.tolerance;
  settings.time_limit_s = options.time_limit_s;
  settings.warm_start = false;
  settings.ipm.engine = engine;
  std::vector<double> wall, setup, solve;
  double spent = 0.0;
  QpResult result;
  while (true) {
    const auto start = std::chrono::steady_clock::now();
    try {
      std::unique_ptr<QpSolver> solver = MakeQpSolver(backend);
      result = solver->Solve(qp, settings);
    } catch (const std::exception& e) {
      result = QpResult{};
      result.status = QpStatus::kNumericalError;
      result.message = std::string("exception: ") + e.what();
    }
    wall.push_back(
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count());
    setup.push_back(result.setup_time_s);
    solve.push_back(result.solve_time_s);
    spent += wall.back();
    if (result.status != QpStatus::kSolved ||
        RepeatsDone(options, static_cast<int>(wall.size()), spent))
      break;
  }
  rec.runs = static_cast<int>(wall.size());
  rec.status = result.status;
  rec.message = result.message;
  rec.iterations = result.iterations;
  rec.time_s = Median(wall);
  rec.setup_time_s = Median(setup);
  rec.solve_time_s = Median(solve);
  if (rec.iterations > 0) rec.time_per_iteration_s = rec.solve_time_s / rec.iterations;
  if (result.status == QpStatus::kSolved && result.x.size() == qp.n()) {
    rec.objective = qp.Objective(result.x);
    MpcPlan plan;
    builder.ExtractPlan(result.x, &plan);
    run.u = plan.u;
  }
  return run;
}

// The median time of builder->Update with a changed model (see RunMpcScaling); the
// builder ends at data's model.
double TimeModelUpdate(const MpcScalingOptions& options, const MpcStepData& data,
                       MpcQpBuilder* builder) {
  MpcStepData moved = data;
  double& a00 = moved.models[0].A(0, 0);
  a00 += 1e-4 * (1.0 + std::abs(a00));
  std::vector<double> times;
  double spent = 0.0;
  while (true) {
    const MpcStepData& next = times.size() % 2 == 0 ? moved : data;
    const auto start = std::chrono::steady_clock::now();
    const bool changed = builder->Update(next);
    times.push_back(
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count());
    if (!changed) throw std::logic_error("TimeModelUpdate: the model did not change");
    spent += times.back();
    const int runs = static_cast<int>(times.size());
    if (runs % 2 == 0 && RepeatsDone(options, runs, spent)) break;  // Back at `data`.
  }
  return Median(times);
}

std::string RecordName(const MpcScalingRecord& r) {
  return r.backend + "/" + r.formulation + (r.engine.empty() ? "" : "/" + r.engine);
}

}  // namespace

MassChainMpc MakeMassChainMpc(int nx, int nu, int p) {
  if (nx < 2 || nx % 2 != 0) {
    throw std::invalid_argument("MakeMassChainMpc: nx = " + std::to_string(nx) +
                                " must be even and >= 2");
  }
  if (nu < 1) throw std::invalid_argument("MakeMassChainMpc: nu must be >= 1");
  if (p < 1) throw std::invalid_argument("MakeMassChainMpc: p must be >= 1");
  const int masses = nx / 2;
  constexpr double kSpring = 1.0, kDamper = 0.1, kTs = 0.5;
  // Continuous model: ṗ = v, v̇ = −K p − C v + F u (unit masses, walls at both ends).
  Eigen::MatrixXd K = Eigen::MatrixXd::Zero(masses, masses);
  for (int i = 0; i < masses; ++i) {
    K(i, i) = 2.0 * kSpring;
    if (i > 0) K(i, i - 1) = -kSpring;
    if (i + 1 < masses) K(i, i + 1) = -kSpring;
  }
  Eigen::MatrixXd Ac = Eigen::MatrixXd::Zero(nx, nx);
  Ac.topRightCorner(masses, masses).setIdentity();
  Ac.bottomLeftCorner(masses, masses) = -K;
  Ac.bottomRightCorner(masses, masses) = -(kDamper / kSpring) * K;
  Eigen::MatrixXd Bc = Eigen::MatrixXd::Zero(nx, nu);
  for (int i = 0; i < nu; ++i) {
    const int mass = nu <= masses ? i * masses / nu : i % masses;
    Bc(masses + mass, i) = 1.0;
  }
  const int ny = masses + 1;
  Eigen::MatrixXd C = Eigen::MatrixXd::Zero(ny, nx);
  C.topLeftCorner(masses, masses).setIdentity();
  C(masses, 0) = 1.0;
  if (masses > 1) C(masses, 1) = -1.0;
  const StateSpace d = DiscretizeZoh(MakeStateSpace(Ac, Bc, C), kTs);

  MassChainMpc mc;
  MpcProblem& pr = mc.problem;
  pr.nx = nx;
  pr.nu = nu;
  pr.nv = 0;
  pr.ny = ny;
  pr.prediction_horizon = p;
  pr.control_horizon = p;
  pr.output_weight = Eigen::MatrixXd::Ones(ny, 1);
  pr.output_weight(masses, 0) = 0.0;
  pr.input_weight = Eigen::MatrixXd::Constant(nu, 1, 0.01);
  pr.input_rate_weight = Eigen::MatrixXd::Constant(nu, 1, 0.1);
  pr.u_min = Eigen::VectorXd::Constant(nu, -0.5);
  pr.u_max = Eigen::VectorXd::Constant(nu, 0.5);
  pr.du_min = Eigen::VectorXd::Constant(nu, -0.3);
  pr.du_max = Eigen::VectorXd::Constant(nu, 0.3);
  pr.y_min = Eigen::VectorXd::Constant(ny, -0.7);
  pr.y_max = Eigen::VectorXd::Constant(ny, 0.7);
  pr.y_min(masses) = -1.2;
  pr.y_max(masses) = 1.2;

  MpcStepData& data = mc.data;
  MpcStageModel model;
  model.A = d.A;
  model.Bu = d.B;
  model.Bv = Eigen::MatrixXd::Zero(nx, 0);
  model.C = d.C;
  model.Dv = Eigen::MatrixXd::Zero(ny, 0);
  data.models.push_back(std::move(model));
  data.x0 = Eigen::VectorXd::Zero(nx);
  data.u_prev = Eigen::VectorXd::Zero(nu);
  data.y_ref = Eigen::MatrixXd::Zero(ny, 1);
  for (int i = 0; i < masses; ++i) data.y_ref(i, 0) = i % 2 == 0 ? 1.0 : -1.0;
  return mc;
}

void MpcScalingOptions::Validate() const {
  CheckList("--nx", nx, true, kMaxBenchDimension);
  CheckList("--nu", nu, false, kMaxBenchDimension);
  CheckList("--p", p, false, kMaxHorizon);
  // The largest grid point's QP, before any is built (the grid is their product).
  const double most =
      static_cast<double>(*std::max_element(p.begin(), p.end())) *
      (*std::max_element(nx.begin(), nx.end()) + *std::max_element(nu.begin(), nu.end()));
  if (most > kMaxBenchVariables) {
    throw InputError("--p", "",
                     "the largest grid point has p · (nx + nu) = " + RoundTripText(most) +
                         " QP variables: at most " + RoundTripText(kMaxBenchVariables) +
                         " (the size limit)");
  }
  if (!(tolerance > 0.0) || !std::isfinite(tolerance)) {
    throw InputError("--tol", "", "must be a finite number > 0");
  }
  if (!(time_limit_s > 0.0) || !std::isfinite(time_limit_s)) {
    throw InputError("--time-limit", "", "must be a finite number > 0");
  }
  if (min_repeats < 1) throw InputError("--repeat", "", "must be ≥ 1");
  if (!(min_time_s >= 0.0)) throw InputError("min_time_s", "", "must be ≥ 0");
}

MpcScalingReport RunMpcScaling(const MpcScalingOptions& options,
                               const std::function<void(const std::string&)>& progress) {
  options.Validate();
  std::vector<std::string> solvers;
  const std::vector<QpSolverInfo> known = ListQpSolvers();
  const auto find = [&known](const std::string& id) -> const QpSolverInfo* {
    for (const QpSolverInfo& info : known) {
      if (info.id == id) return &info;
    }
    return nullptr;
  };
  if (options.solvers.empty()) {
    for (const char* id : {"active_set", "admm", "ipopt", "ipm"}) {
      const QpSolverInfo* info = find(id);
      if (info != nullptr && info->available) solvers.emplace_back(id);
    }
  } else {
    for (const std::string& id : options.solvers) {
      const QpSolverInfo* info = find(id);
      if (info == nullptr) throw InputError("--solvers", id, "unknown QP backend");
      if (!info->available) {
        throw InputError("--solvers", id, "QP backend not available in this build");
      }
      if (std::find(solvers.begin(), solvers.end(), id) == solvers.end()) {
        solvers.push_back(id);
      }
    }
  }
  if (solvers.empty()) throw InputError("--solvers", "", "no backend available");

  MpcScalingReport report;
  report.cpu_model = CpuModel();
  report.cores = static_cast<int>(std::thread::hardware_concurrency());
  report.tolerance = options.tolerance;
  report.time_limit_s = options.time_limit_s;
  std::map<std::string, int> over_limit;  // combination → the p it first timed out at
  const MpcFormulation formulations[] = {
      MpcFormulation::kCondensed, MpcFormulation::kSparse, MpcFormulation::kStagewise};
  for (int nx : options.nx) {
    for (int nu : options.nu) {
      for (int p : options.p) {
        ThrowIfInterrupted(std::to_string(report.results.size()) +
                           " records were done (not written); rerun with --nx, --nu or "
                           "--p for part of the grid");
        const MassChainMpc mc = MakeMassChainMpc(nx, nu, p);
        std::vector<ScalingRun> runs;
        for (MpcFormulation f : formulations) {
          std::unique_ptr<MpcQpBuilder> builder = MakeMpcQpBuilder(f);
          builder->Setup(mc.problem, mc.data);
          const double model_update_s = TimeModelUpdate(options, mc.data, builder.get());
          for (const std::string& id : solvers) {
            if (id == "active_set" && f != MpcFormulation::kCondensed) continue;  // dense
            std::vector<IpmEngine> engines = {IpmEngine::kAuto};
            if (id == "ipm" && f == MpcFormulation::kStagewise) {
              engines = {IpmEngine::kKkt, IpmEngine::kRiccati};
            }
            for (IpmEngine engine : engines) {
              ThrowIfInterrupted("the grid was interrupted (nothing written)");
              // Once over the time limit at a smaller p (same nx, nu), a combination is
              // not run at the larger ones: a run's set-up is not bounded by the limit.
              const std::string key = std::to_string(nx) + "/" + std::to_string(nu) +
                                      "/" + std::string(to_string(f)) + "/" + id + "/" +
                                      (id == "ipm" ? IpmEngineName(engine) : "");
              ScalingRun run;
              const auto timed_out = over_limit.find(key);
              if (timed_out != over_limit.end() && timed_out->second < p) {
                run.record.backend = id;
                run.record.formulation = std::string(to_string(f));
                run.record.engine = id == "ipm" ? IpmEngineName(engine) : "";
                run.record.n = builder->qp().n();
                run.record.m = builder->qp().m();
                run.record.status = QpStatus::kTimeLimit;
                run.record.time_s = std::numeric_limits<double>::quiet_NaN();
                run.record.setup_time_s = run.record.solve_time_s = run.record.time_s;
                run.record.message = "not run: over the time limit at p = " +
                                     std::to_string(timed_out->second);
              } else {
                run = RunOne(options, *builder, id, id == "ipm", engine);
                if (run.record.status == QpStatus::kTimeLimit ||
                    run.record.time_s > options.time_limit_s) {
                  over_limit.emplace(key, p);
                }
              }
              run.record.nx = nx;
              run.record.nu = nu;
              run.record.p = p;
              run.record.model_update_time_s = model_update_s;
              if (progress) {
                std::ostringstream s;
                s << "nx " << nx << " nu " << nu << " p " << p << " "
                  << RecordName(run.record) << ": " << to_string(run.record.status)
                  << ", " << run.record.iterations << " it, " << std::setprecision(3)
                  << run.record.time_s * 1e3 << " ms";
                progress(s.str());
              }
              runs.push_back(std::move(run));
            }
          }
        }
        // The reference plan: active_set on condensed, else ipm kkt on stagewise.
        const ScalingRun* ref = nullptr;
        for (const auto& [backend, formulation] :
             {std::pair{"active_set", "condensed"}, std::pair{"ipm", "stagewise"}}) {
          for (const ScalingRun& r : runs) {
            if (ref == nullptr && r.u.size() > 0 && r.record.backend == backend &&
                r.record.formulation == formulation &&
                (r.record.engine.empty() || r.record.engine == "kkt")) {
              ref = &r;
            }
          }
        }
        // Copied first: the records are moved out below, the reference among them.
        const std::string ref_name = ref != nullptr ? RecordName(ref->record) : "";
        const Eigen::MatrixXd ref_u = ref != nullptr ? ref->u : Eigen::MatrixXd();
        for (ScalingRun& r : runs) {
          if (ref != nullptr) {
            r.record.reference = ref_name;
            if (r.u.size() > 0) {
              r.record.max_deviation = (r.u - ref_u).cwiseAbs().maxCoeff();
            }
          }
          report.results.push_back(std::move(r.record));
        }
      }
    }
  }
  return report;
}

void WriteMpcScalingJson(const MpcScalingReport& report, std::ostream& out) {
  const auto number = [](double v) -> nlohmann::ordered_json {
    if (std::isfinite(v)) return v;
    return nullptr;
  };
  nlohmann::ordered_json j;
  j["machine"] = {{"cpu", report.cpu_model}, {"cores", report.cores}};
  j["tolerance"] = report.tolerance;
  j["time_limit_s"] = report.time_limit_s;
  nlohmann::ordered_json results = nlohmann::ordered_json::array();
  for (const MpcScalingRecord& r : report.results) {
    nlohmann::ordered_json e;
    e["nx"] = r.nx;
    e["nu"] = r.nu;
    e["p"] = r.p;
    e["backend"] = r.backend;
    e["formulation"] = r.formulation;
    e["engine"] = r.engine;
    e["n"] = r.n;
    e["m"] = r.m;
    e["status"] = std::string(to_string(r.status));
    e["iterations"] = r.iterations;
    e["runs"] = r.runs;
    e["time_s"] = number(r.time_s);
    e["setup_time_s"] = number(r.setup_time_s);
    e["solve_time_s"] = number(r.solve_time_s);
    e["time_per_iteration_s"] = number(r.time_per_iteration_s);
    e["objective"] = number(r.objective);
    e["max_deviation"] = number(r.max_deviation);
    e["reference"] = r.reference;
    e["model_update_time_s"] = number(r.model_update_time_s);
    if (!r.message.empty()) e["message"] = r.message;
    results.push_back(std::move(e));
  }
  j["results"] = std::move(results);
  out << j.dump(1) << "\n";
}

void WriteMpcScalingMarkdown(const MpcScalingReport& report, std::ostream& out) {
  out << "| nx | nu | p | backend | formulation | engine | status | iterations | median "
         "time (µs) | per iteration (µs) | max deviation | model update (µs) |\n"
      << "|---:|---:|---:|---|---|---|---|---:|---:|---:|---:|---:|\n";
  for (const MpcScalingRecord& r : report.results) {
    out << "| " << r.nx << " | " << r.nu << " | " << r.p << " | " << r.backend << " | "
        << r.formulation << " | " << r.engine << " | " << to_string(r.status) << " | "
        << r.iterations << " | " << std::fixed << std::setprecision(1) << 1e6 * r.time_s
        << " | " << 1e6 * r.time_per_iteration_s << " | " << std::defaultfloat
        << std::setprecision(2) << r.max_deviation << " | " << std::fixed
        << std::setprecision(1) << 1e6 * r.model_update_time_s << std::defaultfloat
        << " |\n";
  }
  out << "\n"
      << report.cpu_model << ", " << report.cores << " cores; tolerance "
      << report.tolerance << ", time limit " << report.time_limit_s << " s per solve\n";
}

}  // namespace ampc
