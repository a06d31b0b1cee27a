#pragma once

/// @file
/// studies/tuning/: tuning the controllers: the autotuning of one cascade's parameter
/// space against the scenario cost (this file) and the fair study, every cascade tuned
/// with the same budget and the paper's claims judged again (fair_study.h).
///
/// Autotuning on NLopt: a controller's registered parameters (its ParameterSpace, inner
/// and outer loops both) searched against one scenario cost, the same for every
/// controller, with a global stage and a local derivative-free polish inside one budget
/// of evaluations. Every evaluation is logged as it happens; a run resumed from its log
/// ends where an uninterrupted one would, whatever the thread count.

#include <cstdint>
#include <filesystem>
#include <functional>
#include <string>
#include <vector>

#include "ampc/studies/controllers/registry.h"
#include "ampc/studies/engine/closed_loop.h"
#include "ampc/studies/engine/study_config.h"
#include "ampc/studies/sweeps/job_runner.h"

namespace ampc {

/// The scenario cost, J = IAE_x + w_θ·IAE_θ + w_u·ISCI over the run (the metrics'
/// definitions), plus for a run that falls at t_f of T a penalty fall_penalty·(2 −
/// t_f/T): finite, and larger the earlier it falls, so that a search sees a slope. A
/// candidate whose design or run fails costs 3·fall_penalty.
double ScenarioCost(const RunMetrics& metrics, double duration, const TuningSettings& t);

/// What a candidate whose design fails costs.
double FailedCost(const TuningSettings& t);

/// The cost of `controller` under `config`'s tuning settings: the scenario on
/// tuning.plant for each of tuning.seeds (noise seed) × tuning.payloads (schedule),
/// combined by tuning.robust (mean or worst). The runs go in parallel on up to `threads`
/// threads; the value does not depend on their number. A run whose design fails
/// (DesignError) or whose simulation diverges costs FailedCost; `failure`, when given,
/// receives the first such reason in seed order ("" when none).
/// @throws Interrupted on SIGINT/SIGTERM.
double TuningCostOf(const StudyConfig& config, const ControllerSettings& controller,
                    int threads = 1, std::string* failure = nullptr);

/// The same with the runs on `runner` (threads, or MPI ranks: collective, every process
/// gets the cost).
double TuningCostOf(const StudyConfig& config, const ControllerSettings& controller,
                    JobRunner& runner, std::string* failure = nullptr);

/// Progress of a tuning run.
struct AutotuneProgress {
  int evaluations = 0;   ///< Done (including those read back from the log).
  int budget = 0;        ///< Of at most this many.
  double best = 0.0;     ///< Lowest cost so far.
  double elapsed_s = 0;  ///< Wall time of this process.
};

/// Options of Autotune.
struct AutotuneOptions {
  std::string controller;  ///< Registered name.
  int threads = 1;         ///< Threads for the evaluations, ≥ 1.
  /// Where each candidate's runs go (e.g. MPI ranks: every process calls Autotune, the
  /// root alone writes the log); null: `threads` threads of this process.
  JobRunner* runner = nullptr;
  std::filesystem::path log;  ///< Evaluation log (CSV), appended as it goes.
  bool resume = false;        ///< Reuse the evaluations of an existing log.
  std::function<void(const AutotuneProgress&)> progress;  ///< After each evaluation.
  /// A candidate scored as failed: its evaluation number and why (design failure with
  /// the reason and parameters, or divergence with the step and state).
  std::function<void(int, const std::string&)> failed;
};

/// Result of Autotune.
struct AutotuneResult {
  ControllerSettings hand;              ///< The starting (hand-tuned) section.
  ControllerSettings tuned;             ///< The best section found.
  double hand_cost = 0.0;               ///< Cost of the starting section.
  double tuned_cost = 0.0;              ///< Cost of the best section found.
  int evaluations = 0;                  ///< Of the budget.
  int reused = 0;                       ///< Taken from the log of an interrupted run.
  std::vector<std::string> parameters;  ///< The names searched.
};

/// Tunes options.controller's section of `config` (the hand-tuned start) with
/// config.tuning.
/// @throws InputError for bad settings, or a log that belongs to another run;
///         std::runtime_error when the log cannot be written.
AutotuneResult Autotune(const StudyConfig& config, const AutotuneOptions& options);

/// `config` with `result.tuned` in place of its section, as YAML loadable by
/// `ampc study paper --config`, headed by comments that record the costs reached.
std::string TunedConfigYaml(const StudyConfig& config, const AutotuneResult& result);

}  // namespace ampc
