// The departures from the paper: the paper's settings as data, applied by
// `--settings paper`, and the departures table whose reasons come from runs with the
// paper's values.

#include "ampc/studies/report/departures.h"

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "ampc/common/number_text.h"
#include "ampc/studies/controllers/registry.h"
#include "ampc/studies/engine/study_config.h"
#include "ampc/studies/engine/study_engine.h"
#include "ampc/studies/report/paper_settings.h"
#include "support/read_text.h"
#include "support/run_ampc.h"

namespace ampc {
namespace {
namespace departures_test {  // its own names in the unity build of the test program

namespace fs = std::filesystem;

using ampc::testing::ReadText;

// 10 s: long enough for LQG/LQG's paper weights to fall (at 4.5 s on the paper scenario).
StudyConfig ShortStudy(std::vector<std::string> controllers) {
  StudyConfig config;
  config.scenario.duration = 10.0;
  config.scenario.reference.points = {{0, 0}, {2, 0.5}};
  config.scenario.payload.points = {{0, 0}, {6, 0.2}};
  config.controllers = std::move(controllers);
  return config;
}

const DepartureRow* FindRow(const Departures& d, const std::string& controller,
                            const std::string& setting) {
  for (const DepartureRow& r : d.rows) {
    if (r.settable && r.controller == controller && r.setting == setting) return &r;
  }
  return nullptr;
}

TEST(PaperSettingsTest, SettingsPaperAppliesThePaperValuesOverTheConfiguration) {
  StudyConfig config;
  ControllerSettings pid = DefaultSettings("pid_pid");
  pid.SetNumber("inner.derivative_filter_s", 0.02);  // a field the paper does not state
  config.sections.insert_or_assign("pid_pid", pid);
  ApplyPaperSettings(&config);
  const ControllerSettings p = config.Settings("pid_pid");
  EXPECT_EQ(p.Number("inner.kp"), -77.306);
  EXPECT_EQ(p.Number("inner.ki"), -8.721);
  EXPECT_EQ(p.Number("inner.kd"), -28.862);
  EXPECT_EQ(p.Number("outer.kp"), 0.426);
  EXPECT_EQ(p.Number("outer.ki"), 0.02);
  EXPECT_EQ(p.Number("outer.kd"), 1.319);
  EXPECT_EQ(p.Number("inner.derivative_filter_s"), 0.02);  // kept from the file
  EXPECT_EQ(config.Settings("lqg_lqg").Numbers("inner.q"),
            (std::vector<double>{0.01, 0.01}));
  EXPECT_EQ(config.Settings("lqg_lqg").Number("outer.qi"), 0.8);
  EXPECT_EQ(config.Settings("fbl_lqg").Number("k"), 10.0);
  EXPECT_EQ(config.Settings("fbl_lqg").Number("alpha"), 0.1);
  EXPECT_EQ(config.Settings("fbl_lqg").Number("outer.qi"), 0.6);
  EXPECT_EQ(config.Settings("ampc_lqg").Number("output_weight"), 1.0);
  EXPECT_EQ(config.Settings("ampc_lqg").Integer("prediction_horizon"), 10);
  EXPECT_EQ(config.scenario, StudyConfig{}.scenario);  // the scenario is not touched
  // Every entry names its source and fits its field.
  for (const PaperSetting& s : PaperSettings()) {
    EXPECT_FALSE(s.source.empty()) << s.controller << " " << s.field;
    EXPECT_NO_THROW(DefaultSettings(s.controller).Spec(s.field)) << s.field;
  }
}

TEST(DeparturesTest, DescribeOutcomeSaysWhatARunDid) {
  RunMetrics fell;
  fell.fell = true;
  fell.fell_at = 4.5;
  RunMetrics stood;
  stood.iae_x = 15.78;
  EXPECT_EQ(DescribeOutcome(fell, &stood), "falls at 4.5 s (ours: does not fall)");
  RunMetrics ran;
  ran.iae_x = 208.9;
  EXPECT_EQ(DescribeOutcome(ran, &stood), "IAE_x 208.9 (ours 15.78)");
  EXPECT_EQ(DescribeOutcome(ran, nullptr), "does not fall; IAE_x 208.9");
}

// The default configuration departs in the PID gains, among others; the reason of a
// departing row is what the run with the paper's values did (here: LQG/LQG falls, at the
// time a direct run of the paper's values gives).
TEST(DeparturesTest, DefaultConfigurationNamesThePidGainsAndMeasuresTheReasons) {
  const StudyConfig config = ShortStudy({"pid_pid", "lqg_lqg"});
  const std::vector<StudyRun> runs = RunStudy(config, {}, 2);
  const Departures d = MeasureDepartures(config, runs, 2);
  EXPECT_EQ(d.settings, "ours");
  const DepartureRow* inner = FindRow(d, "pid_pid", "inner gains kp/ki/kd");
  const DepartureRow* outer = FindRow(d, "pid_pid", "outer gains kp/ki/kd");
  ASSERT_NE(inner, nullptr);
  ASSERT_NE(outer, nullptr);
  EXPECT_EQ(inner->paper, "kp -77.306, ki -8.721, kd -28.862");
  EXPECT_EQ(inner->ours, "kp -200, ki -300, kd -20");
  EXPECT_EQ(inner->fields,
            (std::vector<std::string>{"inner.kp", "inner.ki", "inner.kd"}));

  ClosedLoopResult direct =
      RunController(WithPaperSettings(config.Settings("lqg_lqg")), config.scenario,
                    config.plant, config.integration);
  ASSERT_TRUE(direct.metrics.fell);
  const std::string falls = "falls at " + TableNumberText(*direct.metrics.fell_at) + " s";
  const DepartureRow* weights = FindRow(d, "lqg_lqg", "inner weights q/qi/r");
  ASSERT_NE(weights, nullptr);
  EXPECT_NE(weights->reason.find("of all its rows together: " + falls), std::string::npos)
      << weights->reason;
  // Each row of a cascade departing in several rows is also run alone.
  ASSERT_TRUE(weights->row_alone.has_value());
  ClosedLoopResult alone =
      RunController(WithPaperSettings(config.Settings("lqg_lqg"), weights->fields),
                    config.scenario, config.plant, config.integration);
  EXPECT_EQ(weights->row_alone->iae_x, alone.metrics.iae_x);
  EXPECT_EQ(weights->reason.find("paper's values of this row alone: " +
                                 DescribeOutcome(alone.metrics, &runs[1].result.metrics)),
            0u)
      << weights->reason;

  const std::string md = DeparturesMarkdown(d);
  EXPECT_NE(md.find("| PID/PID | inner gains kp/ki/kd | kp -77.306"), std::string::npos)
      << md;
  EXPECT_NE(md.find(falls), std::string::npos);
  // The rows that are no settings field are listed too, e.g. the derivative filters.
  EXPECT_NE(md.find("derivative filters"), std::string::npos);
  const nlohmann::json j = nlohmann::json::parse(DeparturesJson(d));
  EXPECT_EQ(j["settings"], "ours");
  ASSERT_EQ(j["paper_values_runs"].size(), 2u);
  EXPECT_EQ(j["paper_values_runs"][1]["controller"], "lqg_lqg");
  EXPECT_EQ(j["paper_values_runs"][1]["paper_values"]["fell_at"],
            *direct.metrics.fell_at);
}

// A section equal to the paper's values has no departure row, and its cascade is not
// run again.
TEST(DeparturesTest, ASectionWithThePaperValuesHasNoDepartureRow) {
  StudyConfig config = ShortStudy({"pid_pid", "fbl_lqg"});
  config.sections.insert_or_assign("pid_pid",
                                   WithPaperSettings(DefaultSettings("pid_pid")));
  const Departures d = MeasureDepartures(config, RunStudy(config, {}, 2), 2);
  for (const DepartureRow& r : d.rows) {
    EXPECT_FALSE(r.settable && r.controller == "pid_pid") << r.setting;
  }
  EXPECT_NE(FindRow(d, "fbl_lqg", "gains k/α"), nullptr);
  ASSERT_EQ(d.runs.size(), 1u);
  EXPECT_EQ(d.runs[0].controller, "fbl_lqg");
  // The scenario departs (its payload step) and says so.
  EXPECT_NE(DeparturesMarkdown(d).find("scenario: payload"), std::string::npos);
}

// The runs with the paper's values are set beside the study's single runs, which are on
// the nominal plant: a plant spread for the runs over seeds does not reach them.
TEST(DeparturesTest, ThePaperValuesRunOnTheNominalPlantWhateverTheSpread) {
  StudyConfig config = ShortStudy({"pid_pid"});
  const std::vector<StudyRun> runs = RunStudy(config, {}, 1);
  const Departures nominal = MeasureDepartures(config, runs, 1);
  config.uncertainty.plant = {{"link_masses", 0.2}, {"link_lengths", 0.2}};
  const Departures spread = MeasureDepartures(config, runs, 1);
  ASSERT_EQ(nominal.runs.size(), 1u);
  ASSERT_EQ(spread.runs.size(), 1u);
  EXPECT_EQ(spread.runs[0].paper.iae_x, nominal.runs[0].paper.iae_x);
  EXPECT_EQ(DeparturesJson(spread), DeparturesJson(nominal));
}

// `ampc study paper`: report.md opens with the departures table; `--settings paper` runs
// the paper's values, its report says which cascades fall and config.yaml (which names
// the settings set in its first line) reads back to what ran.
TEST(DeparturesTest, StudyPaperOpensWithTheTableAndRunsThePaperSettings) {
  const fs::path dir = fs::path(::testing::TempDir()) / "ampc_departures_test";
  fs::remove_all(dir);
  fs::create_directories(dir);
  const fs::path yaml = dir / "short.yaml";
  std::ofstream(yaml) << "scenario:\n  duration: 10\n  reference: [[0, 0], [2, 0.5]]\n"
                         "  payload: [[0, 0], [6, 0.2]]\n";
  const std::string base = "study paper --no-figures --quiet --threads 2 --config " +
                           yaml.string() + " --controllers pid_pid,lqg_lqg";
  std::string out;
  ASSERT_EQ(testing::RunAmpcExe(base + " --out " + (dir / "ours").string(), &out), 0)
      << out;
  const std::string report = ReadText(dir / "ours" / "report.md");
  const std::size_t title_end = report.find("\n\n");
  EXPECT_EQ(report.find("## Departures from the paper"), title_end + 2) << report;
  EXPECT_NE(report.find("| PID/PID | inner gains kp/ki/kd |"), std::string::npos);
  EXPECT_EQ(ReadText(dir / "ours" / "config.yaml").rfind("# settings: ours", 0), 0u);
  EXPECT_TRUE(fs::exists(dir / "ours" / "departures.json"));

  ASSERT_EQ(testing::RunAmpcExe(
                base + " --settings paper --out " + (dir / "paper").string(), &out),
            0)
      << out;
  const std::string paper = ReadText(dir / "paper" / "report.md");
  EXPECT_NE(paper.find("This run uses the paper's settings (`--settings paper`)"),
            std::string::npos);
  const nlohmann::json metrics =
      nlohmann::json::parse(ReadText(dir / "paper" / "metrics.json"));
  ASSERT_TRUE(metrics["controllers"]["lqg_lqg"]["fell"].get<bool>());
  EXPECT_NE(paper.find("- LQG/LQG: falls at " +
                       TableNumberText(
                           metrics["controllers"]["lqg_lqg"]["fell_at"].get<double>()) +
                       " s"),
            std::string::npos)
      << paper;
  const std::string config_yaml = ReadText(dir / "paper" / "config.yaml");
  EXPECT_EQ(config_yaml.rfind("# settings: paper", 0), 0u);
  const StudyConfig ran = LoadStudyConfig(dir / "paper" / "config.yaml");
  EXPECT_EQ(ran.Settings("pid_pid").Number("inner.kp"), -77.306);
  const nlohmann::json dep =
      nlohmann::json::parse(ReadText(dir / "paper" / "departures.json"));
  EXPECT_EQ(dep["settings"], "paper");

  EXPECT_EQ(testing::RunAmpcExe(
                base + " --settings theirs --out " + (dir / "bad").string(), &out),
            2)
      << out;
  fs::remove_all(dir);
}

}  // namespace departures_test
}  // namespace
}  // namespace ampc
