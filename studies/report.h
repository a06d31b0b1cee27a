#pragma once

/// @file
/// The outputs of a study: metrics.json (deterministic: the same seed gives the same
/// bytes, so wall-clock figures are kept out of it), timing.json (solve and run times),
/// and report.md (the metrics beside the paper's Tables 2, 4, 7, 9, the paper's orderings
/// checked, the figures).

#include <string>
#include <utility>
#include <vector>

#include "ampc/studies/closed_loop.h"
#include "ampc/studies/scenario.h"
#include "ampc/studies/study_engine.h"

namespace ampc {

/// One of the paper's claims checked on the study's numbers.
struct OrderingCheck {
  std::string claim;     ///< The claim as the paper makes it.
  std::string observed;  ///< What this study measured, in words and numbers.
  bool holds = false;    ///< Whether the claim holds here.
  bool testable = true;  ///< False when a controller it needs did not run (or fell).
};

/// The paper's comparisons tested on `runs`: position IAE and ISE ordered
/// AMPC < LQG < FBL < PID, AMPC recovering from the payload step best, PID needing the
/// most control effort (ISCI).
std::vector<OrderingCheck> CheckPaperOrderings(const std::vector<StudyRun>& runs);

/// metrics.json: {"scenario": {...}, "controllers": {NAME: {...}}} with the keys of
/// spec/interfaces.md. Deterministic for a given scenario and seed.
std::string MetricsJson(const Scenario& scenario, const std::vector<StudyRun>& runs);

/// timing.json: per controller the run's wall time and the QP solve times.
std::string TimingJson(const std::vector<StudyRun>& runs);

/// report.md text. `figures` are file names relative to the report's folder.
std::string ReportMarkdown(const Scenario& scenario, const std::string& config_source,
                           const std::vector<StudyRun>& runs,
                           const std::vector<std::string>& figures);

}  // namespace ampc
