#pragma once

/// @file
/// The departures of a study from the paper (paper_settings.h), measured: each setting
/// group where the configuration departs from the paper's values, and for every cascade
/// concerned the outcome of one more run on the same scenario with the paper's values for
/// its section. report.md opens with it (DeparturesMarkdown) and DIR/departures.json
/// holds it (DeparturesJson, docs/file-formats.md).

#include <optional>
#include <string>
#include <vector>

#include "ampc/studies/engine/closed_loop.h"
#include "ampc/studies/engine/study_config.h"
#include "ampc/studies/engine/study_engine.h"

namespace ampc {

/// One row of the departures table.
struct DepartureRow {
  std::string controller;  ///< Controller name ("" for the scenario or the whole study).
  std::string setting;     ///< The setting group ("inner gains kp/ki/kd").
  std::vector<std::string> fields;  ///< Its field keys (empty when not a field).
  std::string paper;                ///< The paper's value(s) as text, or what it says.
  std::string source;               ///< The paper's table or equation.
  std::string ours;                 ///< The run's value(s) as text.
  /// Settable rows: what happened in the run with the paper's values (measured); rows
  /// that are no paper-stated field: empty.
  std::string reason;
  bool settable = false;  ///< A paper-stated controller field (PaperSettings).
  /// When the cascade departs in more than one row: the run with the paper's values for
  /// this row alone (the rest of the section as configured).
  std::optional<RunMetrics> row_alone;
};

/// The outcome of one cascade's run with the paper's values for its section.
struct PaperValuesRun {
  std::string controller;  ///< Controller name.
  RunMetrics paper;        ///< The run with the paper's values.
  RunMetrics ours;         ///< The study's run.
};

/// The departures of one study.
struct Departures {
  std::string settings = "ours";   ///< The settings set the study ran: ours or paper.
  std::vector<DepartureRow> rows;  ///< Settable rows first, then the other departures.
  /// ours: the extra runs with the paper's values, one per departing cascade. paper:
  /// the study's own runs (they are the paper's values).
  std::vector<PaperValuesRun> runs;
};

/// "falls at 4.5 s", "IAE_x 208.9 (ours 15.78); after the payload change(s): peak |e_x|
/// 11.2 m (ours 0.1103 m)", ...: `paper` described against `ours` (null: alone).
std::string DescribeOutcome(const RunMetrics& paper, const RunMetrics* ours);

/// The departures of `config` (the settings set `ours`): a row for every group of
/// PaperSettings of a configured controller whose values differ, and for every scenario
/// setting of PaperScenarioSettings that differs; then PaperNotes. Each cascade with a
/// departing group runs once more on the scenario with WithPaperSettings of its section
/// (RunStudyOverSeeds on the scenario's seed, on up to `threads` threads), and, when it
/// departs in several groups, once per group with that group's paper values alone: a
/// row's reason is those runs' outcomes against `runs` (the study's).
Departures MeasureDepartures(const StudyConfig& config, const std::vector<StudyRun>& runs,
                             int threads = 1);

/// The departures of a study run with the paper's values (`--settings paper`, config
/// already applied): every group applied (reason: the run's own outcome), the scenario
/// settings that still differ, and PaperNotes.
Departures PaperSettingsDepartures(const StudyConfig& config,
                                   const std::vector<StudyRun>& runs);

/// The Markdown section that report.md opens with.
std::string DeparturesMarkdown(const Departures& departures);

/// departures.json: {"settings", "departures": [rows], "paper_values_runs": [...]}
/// (docs/file-formats.md).
std::string DeparturesJson(const Departures& departures);

/// `report` with `section` inserted after its title line (the first paragraph).
std::string InsertAfterTitle(const std::string& report, const std::string& section);

}  // namespace ampc
