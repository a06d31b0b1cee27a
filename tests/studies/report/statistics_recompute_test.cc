// statistics.json and claims.json can be checked by hand: from the rows of per_seed.csv
// of a real (short) study over three seeds, every mean, standard deviation and interval,
// every paired difference with its percent, and every claim comparison follow again,
// computed here independently of the report's code.

#include <cmath>
#include <cstdint>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "ampc/common/csv.h"
#include "ampc/studies/engine/study_config.h"
#include "ampc/studies/engine/study_engine.h"
#include "ampc/studies/report/claims.h"
#include "ampc/studies/report/report.h"

namespace ampc {
namespace {
namespace recompute {  // its own names in the unity build of the test program

using Json = nlohmann::json;

// Student t quantiles for 2 degrees of freedom (three seeds): 97.5 % and 95 %.
constexpr double kT975Df2 = 4.303, kT95Df2 = 2.920;

struct Stats {
  double mean = 0, std = 0, half95 = 0, half90 = 0;
};

Stats Of(const std::vector<double>& v) {
  Stats s;
  for (double x : v) s.mean += x / static_cast<double>(v.size());
  double ss = 0;
  for (double x : v) ss += (x - s.mean) * (x - s.mean);
  s.std = std::sqrt(ss / static_cast<double>(v.size() - 1));
  s.half95 = kT975Df2 * s.std / std::sqrt(static_cast<double>(v.size()));
  s.half90 = kT95Df2 * s.std / std::sqrt(static_cast<double>(v.size()));
  return s;
}

// Equal to round-trip precision: the same sums in another order may differ in the last
// bits, relative to the scale of the numbers involved.
void ExpectClose(double got, double want, double scale, const std::string& what) {
  EXPECT_LE(std::abs(got - want), 1e-12 * std::max(std::abs(scale), 1e-300))
      << what << ": " << got << " against " << want;
}

TEST(StatisticsRecomputeTest, PerSeedCsvReproducesStatisticsAndClaims) {
  StudyConfig config;
  config.scenario.duration = 5.0;
  config.scenario.reference.points = {{0, 0}, {0.5, 0.2}};
  config.scenario.payload.points = {{0, 0}, {2.5, 0.2}};
  const std::vector<std::uint64_t> seeds = {3, 4, 5};
  const std::vector<ControllerSamples> samples = RunStudyOverSeeds(config, seeds, 2);
  ASSERT_EQ(samples.size(), PaperControllers().size());

  // per_seed.csv, read back: controller → metric → values in seed order.
  std::istringstream csv(PerSeedCsv(seeds, samples));
  CsvReader reader(csv, "per_seed.csv");
  std::vector<std::string> header, row;
  ASSERT_TRUE(reader.Next(&header));
  std::map<std::string, std::map<std::string, std::vector<double>>> values;
  std::map<std::string, std::vector<std::string>> seeds_of;
  while (reader.Next(&row)) {
    ASSERT_EQ(row.size(), header.size()) << reader.where();
    ASSERT_EQ(row.back(), "") << "every run completed";
    seeds_of[row[0]].push_back(row[1]);
    for (std::size_t i = 2; i + 1 < row.size(); ++i) {
      if (!row[i].empty())
        values[row[0]][header[i]].push_back(reader.Number(row[i], header[i]));
    }
  }

  const Json stats = Json::parse(StatisticsJson(seeds, samples));
  std::size_t checked = 0;
  for (const ControllerSamples& s : samples) {
    EXPECT_EQ(seeds_of[s.name], (std::vector<std::string>{"3", "4", "5"})) << s.name;
    ASSERT_FALSE(values[s.name]["fell"].empty());
    for (const auto& [key, st] : stats["controllers"][s.name].items()) {
      if (key == "falls" || key == "errors") continue;
      const std::vector<double>& v = values[s.name][key];
      ASSERT_EQ(v.size(), 3u) << s.name << " " << key;
      const Stats want = Of(v);
      const std::string what = s.name + "." + key;
      EXPECT_EQ(st["n"], 3) << what;
      ExpectClose(st["mean"], want.mean, want.mean, what + ".mean");
      ExpectClose(st["std"], want.std, want.mean, what + ".std");
      ExpectClose(st["ci95"][0], want.mean - want.half95, want.mean, what + ".ci95");
      ExpectClose(st["ci95"][1], want.mean + want.half95, want.mean, what + ".ci95");
      ++checked;
    }
    double falls = 0;
    for (double f : values[s.name]["fell"]) falls += f;
    EXPECT_EQ(stats["controllers"][s.name]["falls"].get<double>(), falls) << s.name;
  }
  EXPECT_EQ(checked, samples.size() * 10);  // the ten metrics of statistics.json

  // Every two controllers, on every metric a claim uses, ISE included.
  std::size_t pairs = 0;
  for (std::size_t i = 0; i < samples.size(); ++i) {
    for (std::size_t j = i + 1; j < samples.size(); ++j, ++pairs) {
      const std::string a = samples[i].name, b = samples[j].name;
      const Json& p = stats["paired_differences"][a + " - " + b];
      for (const char* key : {"iae_x", "ise_x", "payload_iae_x", "isci"}) {
        ASSERT_TRUE(p.contains(key)) << a << " - " << b << " " << key;
        std::vector<double> d;
        for (std::size_t k = 0; k < 3; ++k)
          d.push_back(values[a][key][k] - values[b][key][k]);
        const Stats want = Of(d), ref = Of(values[b][key]);
        const double scale = std::abs(ref.mean) + std::abs(Of(values[a][key]).mean);
        const std::string what = a + " - " + b + "." + key;
        ExpectClose(p[key]["mean"], want.mean, scale, what + ".mean");
        ExpectClose(p[key]["std"], want.std, scale, what + ".std");
        ExpectClose(p[key]["ci95"][0], want.mean - want.half95, scale, what + ".ci95");
        ExpectClose(p[key]["ci95"][1], want.mean + want.half95, scale, what + ".ci95");
        ExpectClose(p[key]["reference_mean"], ref.mean, ref.mean, what + ".reference");
        ExpectClose(p[key]["percent"], 100.0 * want.mean / std::abs(ref.mean),
                    100.0 * scale / std::abs(ref.mean), what + ".percent");
      }
    }
  }
  EXPECT_EQ(stats["paired_differences"].size(), pairs);

  // claims.json: every comparison's numbers and verdict, from the rows again.
  const ClaimMargins margins;
  const Json claims = Json::parse(ClaimsJson(margins, CheckPaperClaims(samples, margins),
                                             CheckBeyondPaperClaims(samples, margins)));
  std::size_t comparisons = 0;
  for (const char* part : {"paper", "beyond_the_paper"}) {
    ASSERT_FALSE(claims[part].empty()) << part;
    for (const Json& claim : claims[part]) {
      for (const Json& c : claim["comparisons"]) {
        const std::string a = c["a"], b = c["b"], key = c["metric"];
        const std::string what = std::string(part) + ": " + a + " - " + b + " " + key;
        double fell = 0;
        for (double f : values[a]["fell"]) fell += f;
        for (double f : values[b]["fell"]) fell += f;
        if (fell > 0) {
          EXPECT_EQ(c["verdict"], "not comparable") << what;
          continue;
        }
        std::vector<double> d;
        for (std::size_t k = 0; k < 3; ++k)
          d.push_back(values[a][key][k] - values[b][key][k]);
        const Stats want = Of(d), ref = Of(values[b][key]);
        const double scale = std::abs(ref.mean) + std::abs(Of(values[a][key]).mean);
        const double margin = c["margin"], m = margin * std::abs(ref.mean);
        EXPECT_EQ(c["n"], 3) << what;
        ExpectClose(c["difference"], want.mean, scale, what);
        ExpectClose(c["ci95"][1], want.mean + want.half95, scale, what + " ci95");
        ExpectClose(c["ci90"][0], want.mean - want.half90, scale, what + " ci90");
        ExpectClose(c["percent"], 100.0 * want.mean / std::abs(ref.mean),
                    100.0 * scale / std::abs(ref.mean), what + " percent");
        ExpectClose(c["margin_abs"], m, m, what + " margin");
        const std::string verdict =
            want.mean + want.half95 < -m  ? "holds"
            : want.mean - want.half95 > m ? "fails"
            : -m <= want.mean - want.half90 && want.mean + want.half90 <= m
                ? "equivalent"
                : "inconclusive";
        EXPECT_EQ(c["verdict"], verdict) << what;
        ++comparisons;
      }
    }
  }
  EXPECT_GT(comparisons, 10u);
}

}  // namespace recompute
}  // namespace
}  // namespace ampc
