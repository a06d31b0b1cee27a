#include "ampc/studies/report/departures.h"

#include <algorithm>
#include <nlohmann/json.hpp>
#include <sstream>

#include "ampc/common/number_text.h"
#include "ampc/studies/controllers/registry.h"
#include "ampc/studies/report/paper_settings.h"

namespace ampc {

namespace departures_internal {

using Json = nlohmann::ordered_json;

// A group of PaperSettings: one controller's consecutive fields of one row.
struct Group {
  std::string controller;
  std::string setting;
  std::vector<std::string> fields;
  std::string source;
};

std::vector<Group> Groups(const std::string& controller) {
  std::vector<Group> groups;
  for (const PaperSetting& p : PaperSettings()) {
    if (p.controller != controller) continue;
    if (groups.empty() || groups.back().setting != p.group) {
      groups.push_back({p.controller, p.group, {}, p.source});
    }
    groups.back().fields.push_back(p.field);
  }
  return groups;
}

bool SameValues(const ControllerSettings& a, const ControllerSettings& b,
                const std::vector<std::string>& fields) {
  for (const std::string& f : fields) {
    if (a.Spec(f).kind == SettingKind::kNumbers) {
      if (a.Numbers(f) != b.Numbers(f)) return false;
    } else if (a.Number(f) != b.Number(f)) {
      return false;
    }
  }
  return true;
}

const RunMetrics* FindRun(const std::vector<StudyRun>& runs, const std::string& name) {
  for (const StudyRun& r : runs) {
    if (r.name == name) return &r.result.metrics;
  }
  return nullptr;
}

bool Listed(const StudyConfig& config, const std::string& name) {
  return std::find(config.controllers.begin(), config.controllers.end(), name) !=
         config.controllers.end();
}

void AppendScenarioRows(const StudyConfig& config, Departures* d) {
  for (const PaperScenarioSetting& s : PaperScenarioSettings()) {
    if (!s.departs(config.scenario)) continue;
    DepartureRow row;
    row.setting = "scenario: " + s.setting;
    row.paper = s.paper;
    row.source = s.source;
    row.ours = s.ours(config.scenario);
    d->rows.push_back(std::move(row));
  }
}

void AppendNotes(const StudyConfig& config, Departures* d) {
  for (const PaperNote& n : PaperNotes()) {
    if (!n.controller.empty() && !Listed(config, n.controller)) continue;
    DepartureRow row;
    row.controller = n.controller;
    row.setting = n.topic;
    row.fields = n.fields;
    row.paper = n.paper;
    row.source = n.source;
    row.ours = n.ours;
    if (!n.fields.empty()) {
      row.ours += " " + SettingValuesText(config.Settings(n.controller), n.fields);
    }
    d->rows.push_back(std::move(row));
  }
}

std::string Escape(const std::string& text) {
  std::string out;
  for (char c : text) {
    if (c == '|') out += '\\';
    out += c;
  }
  return out;
}

std::string Brief(const RunMetrics& m) {
  if (!m.error.empty()) return "the run fails: " + m.error;
  if (m.fell) {
    return m.fell_at ? "falls at " + TableNumberText(*m.fell_at) + " s" : "falls";
  }
  return "does not fall";
}

Json MetricsJsonOf(const RunMetrics& m) {
  Json j;
  j["fell"] = m.fell;
  j["fell_at"] = m.fell_at ? Json(*m.fell_at) : Json(nullptr);
  j["iae_x"] = m.iae_x;
  j["iae_theta"] = m.iae_theta;
  j["isci"] = m.isci;
  j["payload_peak_x"] = m.payload_peak_x;
  j["payload_iae_x"] = m.payload_iae_x;
  j["error"] = m.error;
  return j;
}

}  // namespace departures_internal

std::string DescribeOutcome(const RunMetrics& paper, const RunMetrics* ours) {
  using departures_internal::Brief;
  if (!paper.error.empty() || paper.fell) {
    return Brief(paper) + (ours != nullptr ? " (ours: " + Brief(*ours) + ")" : "");
  }
  const bool ours_ran = ours != nullptr && ours->error.empty() && !ours->fell;
  std::string t = (ours == nullptr ? "does not fall; " : "") + std::string("IAE_x ") +
                  TableNumberText(paper.iae_x);
  if (ours != nullptr) {
    t += ours_ran ? " (ours " + TableNumberText(ours->iae_x) + ")"
                  : " (ours: " + Brief(*ours) + ")";
  }
  if (!paper.payload.empty()) {
    t += std::string("; after the payload change") +
         (paper.payload.size() > 1 ? "s" : "") + ": peak |e_x| " +
         TableNumberText(paper.payload_peak_x) + " m";
    if (ours_ran && !ours->payload.empty()) {
      t += " (ours " + TableNumberText(ours->payload_peak_x) + " m)";
    }
  }
  return t;
}

Departures MeasureDepartures(const StudyConfig& config, const std::vector<StudyRun>& runs,
                             int threads) {
  using namespace departures_internal;
  Departures d;
  d.settings = "ours";
  StudyConfig paper_config = config;
  paper_config.controllers.clear();
  // On the nominal plant, as the study's single runs it is set beside (no plant draws).
  paper_config.uncertainty = {};
  for (const std::string& name : config.controllers) {
    if (!HasPaperSettings(name)) continue;
    const ControllerSettings ours = config.Settings(name);
    const ControllerSettings paper = WithPaperSettings(ours);
    for (const Group& g : Groups(name)) {
      if (SameValues(ours, paper, g.fields)) continue;
      DepartureRow row;
      row.controller = name;
      row.setting = g.setting;
      row.fields = g.fields;
      row.paper = SettingValuesText(paper, g.fields);
      row.source = g.source;
      row.ours = SettingValuesText(ours, g.fields);
      row.settable = true;
      d.rows.push_back(std::move(row));
      if (!Listed(paper_config, name)) {
        paper_config.controllers.push_back(name);
        paper_config.sections.insert_or_assign(name, paper);
      }
    }
  }
  if (!paper_config.controllers.empty()) {
    const std::vector<ControllerSamples> samples =
        RunStudyOverSeeds(paper_config, {config.scenario.noise.seed}, threads);
    for (const ControllerSamples& s : samples) {
      PaperValuesRun run;
      run.controller = s.name;
      run.paper = s.runs.front();
      const RunMetrics* ours = FindRun(runs, s.name);
      if (ours != nullptr) run.ours = *ours;
      for (DepartureRow& row : d.rows) {
        if (row.settable && row.controller == s.name) {
          row.reason = "paper's values: " + DescribeOutcome(run.paper, ours);
        }
      }
      d.runs.push_back(std::move(run));
    }
  }
  // A cascade departing in several rows: each row's paper values alone, round by round
  // (round k runs the k-th departing row of every such cascade, in parallel).
  for (std::size_t round = 0;; ++round) {
    StudyConfig alone = config;
    alone.controllers.clear();
    alone.uncertainty = {};
    std::vector<DepartureRow*> probed;
    for (const std::string& name : paper_config.controllers) {
      std::vector<DepartureRow*> mine;
      for (DepartureRow& row : d.rows) {
        if (row.settable && row.controller == name) mine.push_back(&row);
      }
      if (mine.size() < 2 || round >= mine.size()) continue;
      alone.controllers.push_back(name);
      alone.sections.insert_or_assign(
          name, WithPaperSettings(config.Settings(name), mine[round]->fields));
      probed.push_back(mine[round]);
    }
    if (probed.empty()) break;
    const std::vector<ControllerSamples> samples =
        RunStudyOverSeeds(alone, {config.scenario.noise.seed}, threads);
    for (std::size_t i = 0; i < samples.size(); ++i) {
      DepartureRow& row = *probed[i];
      row.row_alone = samples[i].runs.front();
      const RunMetrics* ours = FindRun(runs, row.controller);
      row.reason =
          "paper's values of this row alone: " + DescribeOutcome(*row.row_alone, ours) +
          "; of all its rows together: " +
          row.reason.substr(std::string("paper's values: ").size());
    }
  }
  AppendScenarioRows(config, &d);
  AppendNotes(config, &d);
  return d;
}

Departures PaperSettingsDepartures(const StudyConfig& config,
                                   const std::vector<StudyRun>& runs) {
  using namespace departures_internal;
  Departures d;
  d.settings = "paper";
  for (const std::string& name : config.controllers) {
    if (!HasPaperSettings(name)) continue;
    const ControllerSettings run_settings = config.Settings(name);
    const RunMetrics* m = FindRun(runs, name);
    for (const Group& g : Groups(name)) {
      DepartureRow row;
      row.controller = name;
      row.setting = g.setting;
      row.fields = g.fields;
      row.paper = SettingValuesText(WithPaperSettings(run_settings), g.fields);
      row.source = g.source;
      row.ours = SettingValuesText(run_settings, g.fields);
      row.reason = m != nullptr ? "applied; " + DescribeOutcome(*m, nullptr) : "applied";
      row.settable = true;
      d.rows.push_back(std::move(row));
    }
  }
  for (const StudyRun& r : runs) {
    d.runs.push_back({r.name, r.result.metrics, {}});
  }
  AppendScenarioRows(config, &d);
  AppendNotes(config, &d);
  return d;
}

std::string DeparturesMarkdown(const Departures& d) {
  using departures_internal::Escape;
  std::ostringstream md;
  md << "## Departures from the paper\n\n";
  std::vector<const DepartureRow*> settable, other;
  for (const DepartureRow& r : d.rows) (r.settable ? settable : other).push_back(&r);
  const auto label = [](const std::string& name) {
    return name.empty() ? std::string("—") : ControllerLabel(name);
  };
  if (d.settings == "paper") {
    md << "This run uses the paper's settings (`--settings paper`): every controller "
          "field the paper states has the paper's value, applied over the configuration "
          "(the table below). What happened:\n\n";
    std::string falls, stands;
    for (const PaperValuesRun& r : d.runs) {
      md << "- " << ControllerLabel(r.controller) << ": "
         << DescribeOutcome(r.paper, nullptr) << "\n";
      std::string& list = r.paper.fell ? falls : stands;
      list += (list.empty() ? "" : ", ") + ControllerLabel(r.controller);
      if (r.paper.fell && r.paper.fell_at) {
        list += " (at " + TableNumberText(*r.paper.fell_at) + " s)";
      }
    }
    md << "\nFall: " << (falls.empty() ? "none" : falls)
       << ". Do not fall: " << (stands.empty() ? "none" : stands) << ".\n\n";
    if (!settable.empty()) {
      md << "| cascade | setting | the paper's value, run here | source |\n"
            "|---|---|---|---|\n";
      for (const DepartureRow* r : settable) {
        md << "| " << label(r->controller) << " | " << Escape(r->setting) << " | "
           << Escape(r->ours) << " | " << Escape(r->source) << " |\n";
      }
      md << "\n";
    }
  } else {
    if (settable.empty()) {
      md << "No controller setting of this run departs from the paper's values "
            "(`--settings paper` runs them).\n\n";
    } else {
      md << "Where this run's controller settings depart from the paper's "
            "(`--settings paper` runs the paper's). Each cascade concerned was run once "
            "more on this scenario with the paper's values for its section and, when it "
            "departs in several rows, once per row with that row's paper values alone; "
            "the last column is what those runs did.\n\n";
      md << "| cascade | setting | paper (source) | ours | with the paper's values |\n"
            "|---|---|---|---|---|\n";
      for (const DepartureRow* r : settable) {
        md << "| " << label(r->controller) << " | " << Escape(r->setting) << " | "
           << Escape(r->paper) << " (" << Escape(r->source) << ") | " << Escape(r->ours)
           << " | " << Escape(r->reason) << " |\n";
      }
      md << "\n";
    }
  }
  if (!other.empty()) {
    md << "Other departures: settings the paper does not give, or not settings "
          "fields.\n\n"
          "| cascade | what | paper (source) | this run |\n|---|---|---|---|\n";
    for (const DepartureRow* r : other) {
      md << "| " << label(r->controller) << " | " << Escape(r->setting) << " | "
         << Escape(r->paper) << " (" << Escape(r->source) << ") | " << Escape(r->ours)
         << " |\n";
    }
    md << "\n";
  }
  return md.str();
}

std::string DeparturesJson(const Departures& d) {
  using departures_internal::Json;
  using departures_internal::MetricsJsonOf;
  Json j;
  j["settings"] = d.settings;
  Json rows = Json::array();
  for (const DepartureRow& r : d.rows) {
    Json row;
    row["controller"] = r.controller;
    row["setting"] = r.setting;
    row["fields"] = r.fields;
    row["settable"] = r.settable;
    row["paper"] = r.paper;
    row["source"] = r.source;
    row["ours"] = r.ours;
    row["reason"] = r.reason;
    if (r.row_alone) row["row_alone"] = MetricsJsonOf(*r.row_alone);
    rows.push_back(std::move(row));
  }
  j["departures"] = std::move(rows);
  Json runs = Json::array();
  for (const PaperValuesRun& r : d.runs) {
    Json run;
    run["controller"] = r.controller;
    run["paper_values"] = MetricsJsonOf(r.paper);
    if (d.settings == "ours") run["ours"] = MetricsJsonOf(r.ours);
    runs.push_back(std::move(run));
  }
  j["paper_values_runs"] = std::move(runs);
  return j.dump(2) + "\n";
}

std::string InsertAfterTitle(const std::string& report, const std::string& section) {
  const std::size_t end = report.find("\n\n");
  if (end == std::string::npos) return section + report;
  return report.substr(0, end + 2) + section + report.substr(end + 2);
}

}  // namespace ampc
