#include "ampc/studies/tuning/autotune.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <exception>
#include <fstream>
#include <map>
#include <memory>
#include <sstream>
#include <stdexcept>

#include <nlopt.hpp>

#include "ampc/common/csv.h"
#include "ampc/common/input_error.h"
#include "ampc/common/input_file.h"
#include "ampc/common/number_text.h"
#include "ampc/studies/engine/interrupt.h"
#include "ampc/studies/engine/output_file.h"
#include "ampc/studies/engine/study_engine.h"
#include "ampc/studies/tuning/tuning_common_internal.h"

namespace ampc {

double ScenarioCost(const RunMetrics& m, double duration, const TuningSettings& t) {
  double j = m.iae_x + t.w_theta * m.iae_theta + t.w_u * m.isci;
  if (m.fell) j += t.fall_penalty * (2.0 - m.fell_at.value_or(0.0) / duration);
  return j;
}

double FailedCost(const TuningSettings& t) { return 3.0 * t.fall_penalty; }

double TuningCostOf(const StudyConfig& config, const ControllerSettings& controller,
                    int threads, std::string* failure) {
  const std::unique_ptr<JobRunner> runner = MakeThreadRunner(threads);
  return TuningCostOf(config, controller, *runner, failure);
}

double TuningCostOf(const StudyConfig& config, const ControllerSettings& controller,
                    JobRunner& runner, std::string* failure) {
  const TuningSettings& t = config.tuning;
  const std::size_t np = std::max<std::size_t>(1, t.payloads.size());
  std::vector<std::size_t> jobs(t.seeds.size() * np);
  for (std::size_t i = 0; i < jobs.size(); ++i) jobs[i] = i;
  // Each run's cost as round-trip text (the same double on every process), then a line
  // with why it failed ("" when it did not).
  const std::vector<std::string> texts = runner.Run(jobs, [&](std::size_t i) {
    Scenario s = config.scenario;
    s.plant = t.plant;
    s.noise.seed = t.seeds[i / np];
    if (!t.payloads.empty()) s.payload = t.payloads[i % np];
    double cost = FailedCost(t);
    std::string why;
    try {
      const ClosedLoopResult r =
          RunController(controller, s, config.plant, config.integration);
      // A diverged simulation scores as failed, never as its truncated metrics.
      cost = r.metrics.diverged ? FailedCost(t) : ScenarioCost(r.metrics, s.duration, t);
      if (r.metrics.diverged) why = "the simulation diverged at " + r.metrics.divergence;
    } catch (const std::exception& e) {
      cost = FailedCost(t);  // a design or run that fails scores as failed
      why = e.what();
    }
    return NumberText(cost) + "\n" + why;
  });
  return tuning_internal::CombineCosts(texts, t.robust, failure);
}

namespace {

nlopt::algorithm GlobalAlgorithm(const std::string& name) {
  if (name == "direct_l") return nlopt::GN_DIRECT_L;
  if (name == "crs2") return nlopt::GN_CRS2_LM;
  if (name == "esch") return nlopt::GN_ESCH;
  if (name == "isres") return nlopt::GN_ISRES;
  throw InputError("", "tuning.global", "unknown algorithm '" + name + "'");
}

nlopt::algorithm LocalAlgorithm(const std::string& name) {
  if (name == "bobyqa") return nlopt::LN_BOBYQA;
  if (name == "sbplx") return nlopt::LN_SBPLX;
  if (name == "neldermead") return nlopt::LN_NELDERMEAD;
  throw InputError("", "tuning.local", "unknown algorithm '" + name + "'");
}

std::string Key(const std::vector<double>& u) {
  std::string k;
  for (double x : u) k += NumberText(x) + ",";
  return k;
}

// The objective NLopt calls: unit coordinates → settings → cost, through a cache of the
// evaluations already made (those of an interrupted run's log included), each new one
// appended to the log as it is made.
class Evaluator {
 public:
  Evaluator(const TuningProblem& problem, const ParameterSpace& space,
            const AutotuneOptions& options, JobRunner& runner, int budget)
      : problem_(problem),
        start_(problem.start),
        space_(space),
        options_(options),
        runner_(runner),
        budget_(budget),
        t0_(std::chrono::steady_clock::now()) {}

  // The log's header: three comment lines (what run it belongs to) and the columns.
  static constexpr int kHeaderLines = 4;

  // The log's first lines: what run it belongs to.
  std::string Header() const {
    std::string h = "# ampc autotune log: controller " + start_.name();
    if (options_.restart != 0) h += ", restart " + std::to_string(options_.restart);
    if (options_.space) {  // a box of its own: its bounds are part of the run
      std::string box;
      for (const Parameter& p : space_.parameters()) {
        box += NumberText(p.lower) + ":" + NumberText(p.upper) + ",";
      }
      h += ", box " + std::to_string(std::hash<std::string>{}(box));
    }
    h += "\n# parameters:";
    for (const Parameter& p : space_.parameters()) h += " " + p.name;
    h += "\n# configuration hash: " +
         std::to_string(std::hash<std::string>{}(problem_.configuration)) + "\n" +
         CsvLine(Columns());
    return h + "\n";
  }

  // The log's columns: the evaluation's number, its cost, the unit coordinates.
  std::vector<std::string> Columns() const {
    std::vector<std::string> c = {"evaluation", "cost"};
    for (std::size_t i = 0; i < space_.size(); ++i) {
      c.emplace_back("u");
      c.back() += std::to_string(i);
    }
    return c;
  }

  // Opens the log: fresh, or (resume) read back and continued.
  void OpenLog() {
    created_log_ = runner_.root() && !std::filesystem::exists(options_.log);
    const std::string header = Header();
    std::string kept = header;
    // The root reads the log; every process replays it, so that all hold the same
    // cache and make the same search.
    std::string text;
    if (runner_.root() && options_.resume && std::filesystem::exists(options_.log)) {
      text = ReadInputFile(options_.log);
    }
    text = runner_.Broadcast(text);
    if (!text.empty()) {
      if (text.compare(0, header.size(), header) != 0) {
        throw InputError(options_.log.string(), "",
                         "is the log of another tuning run (controller, parameters or "
                         "configuration differ); remove it or drop --resume");
      }
      // Complete records only: a run killed mid-line left a partial one.
      std::istringstream records(text.substr(header.size()));
      CsvReader csv(records, options_.log.string());
      const std::vector<std::string> columns = Columns();
      std::vector<std::string> fields;
      while (csv.Next(&fields) && csv.ended()) {
        const std::string where = "line " + std::to_string(csv.line() + kHeaderLines);
        if (fields.size() != columns.size()) {
          throw InputError(options_.log.string(), where,
                           "does not hold " + std::to_string(columns.size()) + " values");
        }
        std::vector<double> values;
        for (std::size_t i = 0; i < fields.size(); ++i) {
          values.push_back(
              CsvNumber(fields[i], options_.log.string(), columns[i], where));
        }
        const std::vector<double> u(values.begin() + 2, values.end());
        cache_.emplace(Key(u), values[1]);
        kept += CsvLine(fields) + "\n";
      }
    }
    // The log as kept, then appended to.
    if (!runner_.root()) return;  // the root alone writes
    WriteFileAtomically(options_.log, [&](std::ostream& out) { out << kept; });
    log_.open(options_.log, std::ios::app | std::ios::binary);
    if (!log_) throw std::runtime_error("cannot append to " + options_.log.string());
  }

  double operator()(const std::vector<double>& u) {
    const std::string key = Key(u);
    double cost = 0.0;
    if (const auto it = cache_.find(key); it != cache_.end()) {
      cost = it->second;
      ++reused_;
    } else {
      // Stop before an evaluation, never inside one: the log holds whole ones only.
      ThrowIfInterrupted(ResumeHint());
      ControllerSettings s = start_;
      std::string failure;
      try {
        s.SetParameters(space_names(),
                        space_.FromUnit(Eigen::Map<const Eigen::VectorXd>(
                            u.data(), static_cast<Eigen::Index>(u.size()))));
        cost = problem_.cost(s, runner_, &failure);
      } catch (const Interrupted& e) {  // inside a run: say how to continue
        throw Interrupted(e.signal(), ResumeHint());
      } catch (const tuning_internal::CostOverflow&) {
        // No candidate can be ranked: the run is refused, its log (when it made one and
        // it holds no evaluation) not left behind.
        if (created_log_ && cache_.empty()) {
          log_.close();
          std::error_code ec;
          std::filesystem::remove(options_.log, ec);
        }
        throw;
      } catch (const InputError& e) {
        cost = problem_.failed_cost;  // e.g. control_horizon > prediction_horizon
        failure = e.what();
      }
      if (!failure.empty() && options_.failed) options_.failed(evaluations_ + 1, failure);
      cache_.emplace(key, cost);
      if (runner_.root()) {
        std::vector<std::string> row = {std::to_string(evaluations_ + 1),
                                        NumberText(cost)};
        for (double x : u) row.push_back(NumberText(x));
        log_ << CsvLine(row) << "\n" << std::flush;
        if (!log_) throw std::runtime_error("cannot write " + options_.log.string());
      }
    }
    ++evaluations_;
    if (evaluations_ == 1 || cost < best_cost_) {
      best_cost_ = cost;
      best_ = u;
      last_improvement_ = evaluations_;
    }
    best_so_far_.push_back(best_cost_);
    if (options_.progress) {
      AutotuneProgress p;
      p.evaluations = evaluations_;
      p.budget = budget_;
      p.best = best_cost_;
      p.elapsed_s =
          std::chrono::duration<double>(std::chrono::steady_clock::now() - t0_).count();
      options_.progress(p);
    }
    return cost;
  }

  // How to continue after an interrupt.
  std::string ResumeHint() const {
    return std::to_string(evaluations_) + " evaluations kept in " +
           options_.log.string() + "; continue with the same command and --resume";
  }

  std::vector<std::string> space_names() const {
    std::vector<std::string> n;
    for (const Parameter& p : space_.parameters()) n.push_back(p.name);
    return n;
  }

  int evaluations() const { return evaluations_; }
  int reused() const { return reused_; }
  const std::vector<double>& best() const { return best_; }
  double best_cost() const { return best_cost_; }
  const std::vector<double>& best_so_far() const { return best_so_far_; }
  int last_improvement() const { return last_improvement_; }

 private:
  const TuningProblem& problem_;
  const ControllerSettings& start_;
  const ParameterSpace& space_;
  const AutotuneOptions& options_;
  JobRunner& runner_;
  int budget_ = 0;
  std::chrono::steady_clock::time_point t0_;
  std::vector<double> best_so_far_;
  int last_improvement_ = 0;
  std::map<std::string, double> cache_;
  std::ofstream log_;
  bool created_log_ = false;  // the log did not exist before this run
  int evaluations_ = 0;
  int reused_ = 0;
  std::vector<double> best_;
  double best_cost_ = 0.0;
};

struct StageData {
  Evaluator* evaluator;
  std::exception_ptr error;  // what stopped the stage from inside the objective
};

double Objective(unsigned n, const double* x, double* grad, void* data) {
  (void)grad;  // derivative-free algorithms only
  auto* d = static_cast<StageData*>(data);
  try {
    return (*d->evaluator)(std::vector<double>(x, x + n));
  } catch (...) {
    d->error = std::current_exception();
    throw nlopt::forced_stop();
  }
}

// Runs one NLopt stage of at most `evals` evaluations from `x`; the evaluator keeps the
// best point whatever the stage ends with.
void RunStage(nlopt::algorithm algorithm, int evals, std::vector<double> x,
              Evaluator* evaluator, std::uint64_t seed) {
  if (evals <= 0) return;
  const auto n = static_cast<unsigned>(x.size());
  nlopt::opt opt(algorithm, n);
  opt.set_lower_bounds(std::vector<double>(n, 0.0));
  opt.set_upper_bounds(std::vector<double>(n, 1.0));
  StageData data{evaluator, nullptr};
  opt.set_min_objective(Objective, &data);
  opt.set_maxeval(evals);
  opt.set_initial_step(std::vector<double>(n, 0.05));
  nlopt::srand(seed);
  double f = 0.0;
  try {
    opt.optimize(x, f);
  } catch (const std::exception&) {
    // NLopt's own ends (roundoff, a stage too short for the algorithm to start) end the
    // stage with the best point kept; an error of the evaluation ends the run.
    if (data.error) std::rethrow_exception(data.error);
  }
}

// A point drawn uniformly in the unit box from `seed` (splitmix64: the same numbers on
// every platform).
std::vector<double> SeededPoint(std::size_t n, std::uint64_t seed) {
  std::uint64_t z = seed * 0x9E3779B97F4A7C15ull + 0x632BE59BD9B4E019ull;
  std::vector<double> u(n);
  for (double& x : u) {
    z += 0x9E3779B97F4A7C15ull;
    std::uint64_t v = z;
    v = (v ^ (v >> 30)) * 0xBF58476D1CE4E5B9ull;
    v = (v ^ (v >> 27)) * 0x94D049BB133111EBull;
    v ^= v >> 31;
    x = static_cast<double>(v >> 11) * 0x1.0p-53;
  }
  return u;
}

}  // namespace

AutotuneResult Autotune(const StudyConfig& config, const AutotuneOptions& options) {
  const ControllerSettings hand = config.Settings([&] {
    const auto row = GetController(options.controller, "--controller");
    RequireCascadeController(*row, "", "--controller");
    return row->name;
  }());
  const TuningProblem problem{.start = hand,
                              .tuning = config.tuning,
                              .configuration = StudyConfigYaml(config),
                              .cost =
                                  [&config](const ControllerSettings& s,
                                            JobRunner& runner, std::string* failure) {
                                    return TuningCostOf(config, s, runner, failure);
                                  },
                              .failed_cost = FailedCost(config.tuning)};
  return AutotuneProblem(problem, options);
}

AutotuneResult AutotuneProblem(const TuningProblem& problem,
                               const AutotuneOptions& options) {
  const ControllerSettings& hand = problem.start;
  const ParameterSpace space =
      options.space ? *options.space : hand.definition().parameter_space();
  if (space.size() == 0) {
    throw InputError("", "--controller",
                     "'" + options.controller + "' has nothing to tune");
  }
  const TuningSettings& t = problem.tuning;
  // Checked before any evaluation: the names of the algorithms, then the budget.
  const bool has_global = t.global != "none";
  if (has_global) GlobalAlgorithm(t.global);
  if (t.local != "none") LocalAlgorithm(t.local);
  CheckTuningBudget(t, hand.name(), space.size(), options.budget_field);
  const int budget = TuningBudget(t, space.size());
  const int k = options.restart;
  if (k < 0) throw InputError("", "--restart", "must be >= 0");
  std::unique_ptr<JobRunner> own;
  JobRunner* runner = options.runner;
  if (runner == nullptr) {
    own = MakeThreadRunner(options.threads);
    runner = own.get();
  }
  Evaluator evaluator(problem, space, options, *runner, budget);
  evaluator.OpenLog();

  // Restart 0: the hand-tuned point first (clamped into the search box), then the global
  // stage, then the local polish from the best point so far. Restart k ≥ 1 does not see
  // the hand-tuned point (its cost is computed outside the budget): its global stage
  // samples the box in its own way, or, without one, its local stage starts from a
  // seeded point of the box.
  const Eigen::VectorXd u0 = space.ToUnit(hand.Parameters()).cwiseMax(0.0).cwiseMin(1.0);
  std::vector<double> start(u0.data(), u0.data() + u0.size());
  const std::uint64_t seed = t.seed + static_cast<std::uint64_t>(k);
  double hand_cost = 0.0;
  if (k == 0) {
    hand_cost = evaluator(start);
  } else {
    // As restart 0 scores it: through the unit coordinates of the box.
    ControllerSettings h = hand;
    h.SetParameters(evaluator.space_names(), space.FromUnit(u0));
    hand_cost = problem.cost(h, *runner, nullptr);
    start = SeededPoint(space.size(), seed);
  }
  int global_evals = 0;
  if (has_global) {
    global_evals = std::min(
        budget - evaluator.evaluations(),
        static_cast<int>(std::floor(t.global_share * budget)) - evaluator.evaluations());
  }
  if (global_evals > 0) {
    nlopt::algorithm g = GlobalAlgorithm(t.global);
    if (k > 0 && g == nlopt::GN_DIRECT_L) g = nlopt::GN_DIRECT_L_RAND;
    RunStage(g, global_evals, start, &evaluator, seed);
  }
  std::vector<double> local_start =
      evaluator.evaluations() > 0 ? evaluator.best() : start;
  if (t.local != "none") {
    RunStage(LocalAlgorithm(t.local), budget - evaluator.evaluations(), local_start,
             &evaluator, seed);
  }

  AutotuneResult r{.hand = hand, .tuned = hand};
  r.hand_cost = hand_cost;
  r.tuned_cost = evaluator.best_cost();
  r.evaluations = evaluator.evaluations();
  r.reused = evaluator.reused();
  r.parameters = evaluator.space_names();
  const std::vector<double>& best = evaluator.best();
  const Eigen::VectorXd values = space.FromUnit(Eigen::Map<const Eigen::VectorXd>(
      best.data(), static_cast<Eigen::Index>(best.size())));
  r.tuned.SetParameters(r.parameters, values);
  r.restart = k;
  r.budget = budget;
  r.best_so_far = evaluator.best_so_far();
  r.last_improvement = evaluator.last_improvement();
  r.local_start = local_start;
  r.space = space;
  r.at_bound = AtBound(space, r.tuned.Parameters(), t.bound_tolerance);
  return r;
}

int TuningBudget(const TuningSettings& t, std::size_t parameters) {
  if (t.budget_per_parameter > 0) {
    return t.budget_per_parameter * static_cast<int>(parameters);
  }
  return t.budget;
}

int MinimumBudget(const TuningSettings& t, std::size_t parameters) {
  const int n = static_cast<int>(parameters);
  int local_min = 0;
  if (t.local == "bobyqa") local_min = 2 * n + 2;
  if (t.local == "sbplx" || t.local == "neldermead") local_min = n + 2;
  if (local_min == 0) return 2;
  // The local stage gets what the hand-tuned point and the global stage leave (Autotune).
  for (int b = 2;; ++b) {
    const int global =
        t.global == "none"
            ? 0
            : std::max(0, static_cast<int>(std::floor(t.global_share * b)) - 1);
    if (b - 1 - std::min(global, b - 1) >= local_min) return b;
  }
}

void CheckTuningBudget(const TuningSettings& t, const std::string& controller,
                       std::size_t parameters, const std::string& field) {
  const int budget = TuningBudget(t, parameters);
  const int minimum = MinimumBudget(t, parameters);
  if (budget >= minimum) return;
  const std::string n = std::to_string(parameters);
  const std::string why =
      controller + " has " + n + " tuned parameters: its local stage (" + t.local +
      ", share " + NumberText(1.0 - t.global_share) + ") needs a budget of at least " +
      std::to_string(minimum) + " evaluations";
  if (t.budget_per_parameter > 0 &&
      (field.empty() || field == "--budget-per-parameter")) {
    const int per =
        (minimum + static_cast<int>(parameters) - 1) / static_cast<int>(parameters);
    throw InputError("", field.empty() ? "tuning.budget_per_parameter" : field,
                     "is " + std::to_string(t.budget_per_parameter) + ": " + why +
                         ", at least " + std::to_string(per) + " per parameter");
  }
  throw InputError("", field.empty() ? "tuning.budget" : field,
                   "is " + std::to_string(budget) + ": " + why);
}

std::vector<BoundHit> AtBound(const ParameterSpace& space, const Eigen::VectorXd& values,
                              double tolerance) {
  std::vector<BoundHit> hits;
  const Eigen::VectorXd u = space.ToUnit(values);
  for (std::size_t i = 0; i < space.size(); ++i) {
    const Parameter& p = space.parameters()[i];
    const double x = values(static_cast<Eigen::Index>(i));
    const double ui = u(static_cast<Eigen::Index>(i));
    const double tol = p.integer ? 0.0 : tolerance;
    if (p.upper > p.lower && ui >= 1.0 - tol)
      hits.push_back({p.name, true, x, p.upper});
    else if (p.upper > p.lower && ui <= tol)
      hits.push_back({p.name, false, x, p.lower});
  }
  return hits;
}

ParameterSpace WidenedSpace(const ParameterSpace& space,
                            const std::vector<BoundHit>& hits, double factor) {
  std::vector<Parameter> ps = space.parameters();
  for (Parameter& p : ps) {
    for (const BoundHit& h : hits) {
      if (h.name != p.name) continue;
      const double width = p.upper - p.lower;
      if (p.log_scale) {  // magnitudes: away from the default
        const bool positive = p.lower > 0.0;
        if (h.upper)
          p.upper = positive ? p.upper * factor : p.upper / factor;
        else
          p.lower = positive ? p.lower / factor : p.lower * factor;
      } else if (h.upper) {
        p.upper += (factor - 1.0) * width;
        if (p.integer) p.upper = std::floor(p.upper);
      } else {
        const double floor =
            p.integer && p.lower >= 1.0 ? 1.0 : (p.lower >= 0.0 ? 0.0 : -INFINITY);
        p.lower = std::max(floor, p.lower - (factor - 1.0) * width);
        if (p.integer) p.lower = std::ceil(p.lower);
      }
    }
  }
  return ParameterSpace(ps);
}

std::filesystem::path RestartLog(const std::filesystem::path& log, int k) {
  if (k == 0) return log;
  std::filesystem::path p = log;
  p.replace_extension();
  return p.string() + ".restart" + std::to_string(k) + ".csv";
}

TuningRestarts JudgeRestarts(std::vector<AutotuneResult> restarts, double margin) {
  TuningRestarts r;
  r.restarts = std::move(restarts);
  if (r.restarts.empty()) return r;
  double lo = r.restarts[0].tuned_cost, hi = lo;
  for (std::size_t i = 0; i < r.restarts.size(); ++i) {
    const double c = r.restarts[i].tuned_cost;
    if (c < r.restarts[r.best].tuned_cost) r.best = i;
    lo = std::min(lo, c);
    hi = std::max(hi, c);
  }
  r.spread = lo != 0.0 ? (hi - lo) / std::abs(lo) : (hi == lo ? 0.0 : INFINITY);
  r.converged = r.spread <= margin;
  return r;
}

TuningRestarts AutotuneRestarts(const StudyConfig& config,
                                const AutotuneOptions& options) {
  return tuning_internal::RunRestarts(
      config.tuning.restarts, config.tuning.restart_margin, options,
      [&config](const AutotuneOptions& o) { return Autotune(config, o); });
}

std::string TunedConfigYaml(const StudyConfig& config, const AutotuneResult& result) {
  StudyConfig tuned = config;
  tuned.sections.insert_or_assign(result.tuned.name(), result.tuned);
  const TuningSettings& t = config.tuning;
  return tuning_internal::TunedHeader(result, t, "the " + t.plant + " plant",
                                      "IAE_x + " + NumberText(t.w_theta) + "·IAE_θ + " +
                                          NumberText(t.w_u) + "·ISCI (+ fall penalty)") +
         StudyConfigYaml(tuned);
}

namespace tuning_internal {

double CombineCosts(const std::vector<std::string>& texts, const std::string& robust,
                    std::string* failure) {
  std::vector<double> costs;
  if (failure != nullptr) failure->clear();
  for (const std::string& text : texts) {
    const std::size_t nl = text.find('\n');
    costs.push_back(std::strtod(text.substr(0, nl).c_str(), nullptr));
    if (failure != nullptr && failure->empty()) *failure = text.substr(nl + 1);
  }
  // Finite metrics give an infinite cost only through weights too large for them: no
  // search can rank candidates by it ("tuned inf"), so the run is refused.
  const auto overflow = [](double cost) {
    return tuning_internal::CostOverflow(
        "", "tuning",
        "a run's cost J is " + NumberText(cost) +
            ": the weights (w_theta, w_u, fall_penalty) are too large, the "
            "cost overflows");
  };
  for (double c : costs) {
    if (!std::isfinite(c)) throw overflow(c);
  }
  if (robust == "worst") return *std::max_element(costs.begin(), costs.end());
  double sum = 0.0;
  for (double c : costs) sum += c;  // in seed order: the same sum for any thread count
  if (!std::isfinite(sum)) throw overflow(sum);
  return sum / static_cast<double>(costs.size());
}

TuningRestarts RunRestarts(
    int restarts, double margin, const AutotuneOptions& options,
    const std::function<AutotuneResult(const AutotuneOptions&)>& run) {
  std::vector<AutotuneResult> results;
  for (int k = 0; k < restarts; ++k) {
    AutotuneOptions o = options;
    o.restart = k;
    o.log = RestartLog(options.log, k);
    results.push_back(run(o));
  }
  return JudgeRestarts(std::move(results), margin);
}

std::string TunedHeader(const AutotuneResult& result, const TuningSettings& t,
                        const std::string& on, const std::string& cost) {
  std::string head = "# Tuned by `ampc autotune --controller " + result.tuned.name() +
                     "`: " + std::to_string(result.evaluations) +
                     " evaluations (budget " + std::to_string(result.budget) + ", " +
                     t.global + " then " + t.local + ") on " + on + ".\n";
  head += "# Cost J = " + cost + ", " + t.robust + " over " +
          std::to_string(t.seeds.size()) + " noise seed(s):\n";
  head +=
      "#   tuned " + NumberText(result.tuned_cost) + ", hand-tuned " +
      NumberText(result.hand_cost) + "; best found at evaluation " +
      std::to_string(result.last_improvement) + " of " +
      std::to_string(result.evaluations) +
      (result.restart != 0 ? " (restart " + std::to_string(result.restart) + ")" : "") +
      "\n";
  for (const BoundHit& h : result.at_bound) {
    head += "#   at its " + std::string(h.upper ? "upper" : "lower") +
            " search bound: " + h.name + " = " + NumberText(h.value) + "\n";
  }
  return head;
}

}  // namespace tuning_internal

}  // namespace ampc
