#include "ampc/studies/report/claims.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include <nlohmann/json.hpp>

#include "ampc/common/number_text.h"
#include "ampc/studies/controllers/registry.h"

namespace ampc {

namespace {

using Json = nlohmann::ordered_json;

const ControllerSamples* FindSamples(const std::vector<ControllerSamples>& all,
                                     const std::string& name) {
  for (const ControllerSamples& s : all) {
    if (s.name == name) return &s;
  }
  return nullptr;
}

std::size_t FallCount(const ControllerSamples& s) {
  std::size_t n = 0;
  for (const RunMetrics& m : s.runs) n += m.fell ? 1 : 0;
  return n;
}

std::size_t ErrorCount(const ControllerSamples& s) {
  std::size_t n = 0;
  for (const RunMetrics& m : s.runs) n += m.error.empty() ? 0 : 1;
  return n;
}

// A percentage with its sign: "+2.02 %", "−0.5 %"; "—" when not finite.
std::string Percent(double p) {
  if (!std::isfinite(p)) return "—";
  return (p > 0.0 ? "+" : "") + TableNumberText(p) + " %";
}

std::string Interval(double low, double high) {
  return "[" + TableNumberText(low) + ", " + TableNumberText(high) + "]";
}

Json Finite(double v) { return std::isfinite(v) ? Json(v) : Json(nullptr); }

// The verdict of a claim from those of its comparisons: the first present of not
// comparable, fails, inconclusive, equivalent, holds.
Verdict Combined(const std::vector<PairComparison>& comparisons) {
  for (Verdict v : {Verdict::kNotComparable, Verdict::kFails, Verdict::kInconclusive,
                    Verdict::kEquivalent}) {
    for (const PairComparison& c : comparisons) {
      if (c.verdict == v) return v;
    }
  }
  return comparisons.empty() ? Verdict::kNotComparable : Verdict::kHolds;
}

}  // namespace

SampleStats ComputeStats(const std::vector<double>& v) {
  SampleStats s;
  s.n = v.size();
  if (v.empty()) return s;
  double sum = 0.0;
  for (double x : v) sum += x;
  s.mean = sum / static_cast<double>(v.size());
  double ss = 0.0;
  for (double x : v) ss += (x - s.mean) * (x - s.mean);
  s.std = v.size() > 1 ? std::sqrt(ss / static_cast<double>(v.size() - 1)) : 0.0;
  const double half = v.size() > 1 ? StudentT975(v.size() - 1) * s.std /
                                         std::sqrt(static_cast<double>(v.size()))
                                   : 0.0;
  s.ci_low = s.mean - half;
  s.ci_high = s.mean + half;
  return s;
}

double StudentT975(std::size_t df) {
  static constexpr double kT[] = {12.706, 4.303, 3.182, 2.776, 2.571, 2.447, 2.365, 2.306,
                                  2.262,  2.228, 2.201, 2.179, 2.160, 2.145, 2.131, 2.120,
                                  2.110,  2.101, 2.093, 2.086, 2.080, 2.074, 2.069, 2.064,
                                  2.060,  2.056, 2.052, 2.048, 2.045, 2.042};
  if (df == 0) return 0.0;
  return df <= 30 ? kT[df - 1] : 1.96;
}

double StudentT95(std::size_t df) {
  static constexpr double kT[] = {6.314, 2.920, 2.353, 2.132, 2.015, 1.943, 1.895, 1.860,
                                  1.833, 1.812, 1.796, 1.782, 1.771, 1.761, 1.753, 1.746,
                                  1.740, 1.734, 1.729, 1.725, 1.721, 1.717, 1.714, 1.711,
                                  1.708, 1.706, 1.703, 1.701, 1.699, 1.697};
  if (df == 0) return 0.0;
  return df <= 30 ? kT[df - 1] : 1.645;
}

std::vector<double> CompletedValues(const ControllerSamples& s,
                                    double RunMetrics::*metric) {
  std::vector<double> v;
  for (const RunMetrics& m : s.runs) {
    if (m.error.empty()) v.push_back(m.*metric);
  }
  return v;
}

std::vector<double> PairedDifferences(const ControllerSamples& a,
                                      const ControllerSamples& b,
                                      double RunMetrics::*metric) {
  std::vector<double> d;
  for (std::size_t k = 0; k < a.runs.size() && k < b.runs.size(); ++k) {
    if (a.runs[k].error.empty() && b.runs[k].error.empty())
      d.push_back(a.runs[k].*metric - b.runs[k].*metric);
  }
  return d;
}

const char* ToString(Verdict v) {
  switch (v) {
    case Verdict::kHolds:
      return "holds";
    case Verdict::kFails:
      return "fails";
    case Verdict::kEquivalent:
      return "equivalent";
    case Verdict::kInconclusive:
      return "inconclusive";
    case Verdict::kNotComparable:
      return "not comparable";
  }
  return "?";
}

const char* MetricKey(ClaimMetric m) {
  switch (m) {
    case ClaimMetric::kIaeX:
      return "iae_x";
    case ClaimMetric::kIseX:
      return "ise_x";
    case ClaimMetric::kPayloadIaeX:
      return "payload_iae_x";
    case ClaimMetric::kIsci:
      return "isci";
  }
  return "?";
}

double RunMetrics::*MetricMember(ClaimMetric m) {
  switch (m) {
    case ClaimMetric::kIaeX:
      return &RunMetrics::iae_x;
    case ClaimMetric::kIseX:
      return &RunMetrics::ise_x;
    case ClaimMetric::kPayloadIaeX:
      return &RunMetrics::payload_iae_x;
    case ClaimMetric::kIsci:
      return &RunMetrics::isci;
  }
  return &RunMetrics::iae_x;
}

double MarginOf(const ClaimMargins& margins, ClaimMetric m) {
  switch (m) {
    case ClaimMetric::kIaeX:
      return margins.iae_x;
    case ClaimMetric::kIseX:
      return margins.ise_x;
    case ClaimMetric::kPayloadIaeX:
      return margins.payload_iae_x;
    case ClaimMetric::kIsci:
      return margins.isci;
  }
  return 0.0;
}

PairComparison ComparePair(const std::vector<ControllerSamples>& all,
                           const std::string& a, const std::string& b, ClaimMetric metric,
                           const ClaimMargins& margins) {
  PairComparison c;
  c.a = a;
  c.b = b;
  c.metric = metric;
  c.margin = MarginOf(margins, metric);
  c.percent = std::numeric_limits<double>::quiet_NaN();
  const std::string la = ControllerLabel(a), lb = ControllerLabel(b);
  const ControllerSamples* sa = FindSamples(all, a);
  const ControllerSamples* sb = FindSamples(all, b);
  if (sa == nullptr || sb == nullptr) {
    c.reason = ControllerLabel(sa == nullptr ? a : b) + " did not run";
  } else if (ErrorCount(*sa) > 0 || ErrorCount(*sb) > 0) {
    const ControllerSamples& s = ErrorCount(*sa) > 0 ? *sa : *sb;
    c.reason = ControllerLabel(s.name) + " has " + std::to_string(ErrorCount(s)) +
               " run(s) that failed";
  } else if (FallCount(*sa) > 0 || FallCount(*sb) > 0) {
    const ControllerSamples& s = FallCount(*sa) > 0 ? *sa : *sb;
    c.reason = ControllerLabel(s.name) + " fell (" + std::to_string(FallCount(s)) +
               " of " + std::to_string(s.runs.size()) + " runs)";
  } else if (sa->runs.size() != sb->runs.size() || sa->runs.empty()) {
    c.reason = "unequal numbers of runs";
  }
  if (!c.reason.empty()) {
    c.text = la + " vs " + lb + ": not comparable, " + c.reason;
    return c;
  }
  double RunMetrics::*member = MetricMember(metric);
  const std::vector<double> d = PairedDifferences(*sa, *sb, member);
  const SampleStats st = ComputeStats(d);
  c.n = st.n;
  c.difference = st.mean;
  c.ci95_low = st.ci_low;
  c.ci95_high = st.ci_high;
  const double half90 =
      c.n > 1 ? StudentT95(c.n - 1) * st.std / std::sqrt(static_cast<double>(c.n)) : 0.0;
  c.ci90_low = st.mean - half90;
  c.ci90_high = st.mean + half90;
  c.reference = ComputeStats(CompletedValues(*sb, member)).mean;
  if (c.reference != 0.0) c.percent = 100.0 * c.difference / std::abs(c.reference);
  c.margin_abs = c.margin * std::abs(c.reference);
  // Beyond the margin on the claimed side (below −margin) or the other (above +margin):
  // the 95 % interval (n = 1: the point); inside it: the 90 % interval (the point).
  if (c.ci95_high < -c.margin_abs) {
    c.verdict = Verdict::kHolds;
  } else if (c.ci95_low > c.margin_abs) {
    c.verdict = Verdict::kFails;
  } else if (-c.margin_abs <= c.ci90_low && c.ci90_high <= c.margin_abs) {
    c.verdict = Verdict::kEquivalent;
  } else {
    c.verdict = Verdict::kInconclusive;
  }
  c.text = la + " − " + lb + " = " + TableNumberText(c.difference);
  if (c.n > 1) {
    c.text += ", 95 % CI " + Interval(c.ci95_low, c.ci95_high);
  } else {
    c.text += " (n = 1, no interval)";
  }
  c.text += ", " + Percent(c.percent) + " of " + lb + ", margin ±" +
            TableNumberText(100.0 * c.margin) + " %: " + ToString(c.verdict);
  return c;
}

ClaimCheck JudgeClaim(const std::vector<ControllerSamples>& all, std::string claim,
                      const std::vector<std::pair<std::string, std::string>>& pairs,
                      ClaimMetric metric, const ClaimMargins& margins) {
  ClaimCheck c;
  c.claim = std::move(claim);
  std::string observed;
  for (const auto& [a, b] : pairs) {
    c.comparisons.push_back(ComparePair(all, a, b, metric, margins));
    observed += (observed.empty() ? "" : "; ") + c.comparisons.back().text;
  }
  // The values, in the order of the controllers the claim names.
  std::vector<std::string> names;
  for (const auto& [a, b] : pairs) {
    for (const std::string& n : {a, b}) {
      if (std::find(names.begin(), names.end(), n) == names.end()) names.push_back(n);
    }
  }
  std::string values;
  for (const std::string& n : names) {
    if (const ControllerSamples* s = FindSamples(all, n)) {
      const SampleStats st = ComputeStats(CompletedValues(*s, MetricMember(metric)));
      values += (values.empty() ? "" : ", ") + ControllerLabel(n) + " " +
                TableNumberText(st.mean);
      if (st.n > 1) values += " ± " + TableNumberText(st.ci_high - st.mean);
    }
  }
  c.observed = observed + (values.empty() ? "" : " — " + values);
  c.verdict = Combined(c.comparisons);
  return c;
}

std::vector<ClaimCheck> CheckPaperClaims(const std::vector<ControllerSamples>& all,
                                         const ClaimMargins& margins,
                                         const std::vector<StudyRun>* noise_free) {
  const std::string ampc = "ampc_lqg", lqg = "lqg_lqg", fbl = "fbl_lqg", pid = "pid_pid";
  std::vector<ClaimCheck> checks;
  const std::vector<std::pair<std::string, std::string>> chain = {
      {ampc, lqg}, {lqg, fbl}, {fbl, pid}};
  checks.push_back(JudgeClaim(all, "position IAE: AMPC/LQG < LQG/LQG < FBL/LQG < PID/PID",
                              chain, ClaimMetric::kIaeX, margins));
  checks.push_back(JudgeClaim(all, "position ISE: AMPC/LQG < LQG/LQG < FBL/LQG < PID/PID",
                              chain, ClaimMetric::kIseX, margins));
  checks.push_back(JudgeClaim(all,
                              "AMPC/LQG responds to the payload changes best (lowest "
                              "IAE_x over their windows, against the other three "
                              "cascades)",
                              {{ampc, lqg}, {ampc, fbl}, {ampc, pid}},
                              ClaimMetric::kPayloadIaeX, margins));
  checks.push_back(JudgeClaim(all, "PID/PID needs the most control effort (largest ISCI)",
                              {{ampc, pid}, {lqg, pid}, {fbl, pid}}, ClaimMetric::kIsci,
                              margins));
  if (noise_free != nullptr) AddNoiseFree(*noise_free, &checks.back());
  return checks;
}

std::vector<ClaimCheck> CheckBeyondPaperClaims(const std::vector<ControllerSamples>& all,
                                               const ClaimMargins& margins) {
  const std::string ampc = "ampc_lqg", mpc = "mpc_lqg", est = "ampc_est_lqg";
  std::vector<ClaimCheck> checks;
  if (FindSamples(all, mpc) == nullptr) return checks;
  checks.push_back(
      JudgeClaim(all,
                 "adaptation pays: AMPC/LQG below the fixed-model MPC/LQG in "
                 "IAE_x over the payload windows",
                 {{ampc, mpc}}, ClaimMetric::kPayloadIaeX, margins));
  if (FindSamples(all, est) != nullptr) {
    checks.push_back(
        JudgeClaim(all,
                   "adaptation on the estimated payload pays: " + ControllerLabel(est) +
                       " below the fixed-model MPC/LQG in IAE_x over the "
                       "payload windows",
                   {{est, mpc}}, ClaimMetric::kPayloadIaeX, margins));
  }
  // Payload-best against every controller run, the toolkit's baselines included.
  std::vector<std::pair<std::string, std::string>> best;
  for (const ControllerSamples& s : all) {
    if (s.name != ampc) best.emplace_back(ampc, s.name);
  }
  checks.push_back(JudgeClaim(all,
                              "AMPC/LQG responds to the payload changes best against "
                              "every controller run, the toolkit's baselines included",
                              best, ClaimMetric::kPayloadIaeX, margins));
  return checks;
}

void AddNoiseFree(const std::vector<StudyRun>& noise_free, ClaimCheck* check) {
  if (check->comparisons.empty() || noise_free.empty()) return;
  double RunMetrics::*member = MetricMember(check->comparisons.front().metric);
  std::vector<std::string> names;
  for (const PairComparison& p : check->comparisons) {
    for (const std::string& n : {p.a, p.b}) {
      if (std::find(names.begin(), names.end(), n) == names.end()) names.push_back(n);
    }
  }
  std::string values;
  for (const std::string& n : names) {
    for (const StudyRun& r : noise_free) {
      if (r.name != n) continue;
      const RunMetrics& m = r.result.metrics;
      check->noise_free.emplace_back(n, m.*member);
      values += (values.empty() ? "" : ", ") + ControllerLabel(n) + " " +
                TableNumberText(m.*member) + (m.fell ? " (fell)" : "");
    }
  }
  if (!values.empty()) {
    check->observed += " — without sensor noise (σ = 0, one run each): " + values;
  }
}

std::string ClaimsMarkdown(const std::vector<ClaimCheck>& checks) {
  std::string md = "| claim | verdict | measured |\n|---|---|---|\n";
  for (const ClaimCheck& c : checks) {
    md += "| " + c.claim + " | **" + ToString(c.verdict) + "** | " + c.observed + " |\n";
  }
  return md;
}

std::string ClaimRulesText(const ClaimMargins& m) {
  return "Each comparison \"A below B\" is judged on the paired difference A − B (same "
         "noise sequences) against a margin of practical equivalence, a share of B's "
         "mean: ±" +
         TableNumberText(100.0 * m.iae_x) + " % for IAE x, ±" +
         TableNumberText(100.0 * m.ise_x) + " % for ISE x, ±" +
         TableNumberText(100.0 * m.payload_iae_x) + " % for the payload IAE_x, ±" +
         TableNumberText(100.0 * m.isci) +
         " % for ISCI (configuration `claims.margins`). *holds* / *fails*: the "
         "difference's 95 % confidence interval lies wholly below −margin / above "
         "+margin; *equivalent*: its 90 % interval lies inside ±margin (two one-sided "
         "tests at 5 %); *inconclusive*: neither; *not comparable*: a controller "
         "concerned fell, has a run that failed, or did not run. With one run (n = 1) "
         "the point difference is set against the margin (beyond: holds or fails, "
         "inside: equivalent). A claim of several comparisons takes the first of not "
         "comparable, fails, inconclusive, equivalent, holds that one of them has: it "
         "holds only when every comparison holds.\n";
}

std::string ClaimsJson(const ClaimMargins& margins, const std::vector<ClaimCheck>& paper,
                       const std::vector<ClaimCheck>& beyond) {
  const auto claims = [](const std::vector<ClaimCheck>& checks) {
    Json list = Json::array();
    for (const ClaimCheck& c : checks) {
      Json comparisons = Json::array();
      for (const PairComparison& p : c.comparisons) {
        Json j;
        j["a"] = p.a;
        j["b"] = p.b;
        j["metric"] = MetricKey(p.metric);
        j["verdict"] = ToString(p.verdict);
        j["margin"] = p.margin;
        if (!p.reason.empty()) {
          j["reason"] = p.reason;
        } else {
          j["n"] = p.n;
          j["difference"] = p.difference;
          j["ci95"] = p.n > 1 ? Json{p.ci95_low, p.ci95_high} : Json(nullptr);
          j["ci90"] = p.n > 1 ? Json{p.ci90_low, p.ci90_high} : Json(nullptr);
          j["reference_mean"] = p.reference;
          j["percent"] = Finite(p.percent);
          j["margin_abs"] = p.margin_abs;
        }
        comparisons.push_back(j);
      }
      Json j = {{"claim", c.claim},
                {"verdict", ToString(c.verdict)},
                {"comparisons", comparisons}};
      if (!c.noise_free.empty()) {
        Json free = Json::object();
        for (const auto& [name, v] : c.noise_free) free[name] = v;
        j["noise_free"] = free;
      }
      list.push_back(j);
    }
    return list;
  };
  Json root;
  root["margins"] = {{"iae_x", margins.iae_x},
                     {"ise_x", margins.ise_x},
                     {"payload_iae_x", margins.payload_iae_x},
                     {"isci", margins.isci}};
  root["paper"] = claims(paper);
  root["beyond_the_paper"] = claims(beyond);
  return root.dump(2) + "\n";
}

}  // namespace ampc
