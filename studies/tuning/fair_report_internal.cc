#include "ampc/studies/tuning/fair_report_internal.h"

#include <algorithm>
#include <cmath>
#include <numeric>

#include "ampc/common/input_error.h"
#include "ampc/common/number_text.h"
#include "ampc/studies/engine/output_file.h"
#include "ampc/studies/sweeps/job_runner.h"

namespace ampc {
namespace fair_internal {

std::string Sig(double v) {
  if (v == 0.0 || !std::isfinite(v)) return NumberText(v);
  const double scale =
      std::pow(10.0, 3 - static_cast<int>(std::floor(std::log10(std::abs(v)))));
  return NumberText(std::round(v * scale) / scale);
}

std::string SeedsText(const std::vector<std::uint64_t>& seeds) {
  std::string t;
  for (std::uint64_t s : seeds) t += (t.empty() ? "" : ", ") + std::to_string(s);
  return t;
}

Json StatsJson(const SampleStats& s) {
  return Json{
      {"n", s.n}, {"mean", s.mean}, {"std", s.std}, {"ci95", {s.ci_low, s.ci_high}}};
}

Json BoundsJson(const std::vector<BoundHit>& hits) {
  Json a = Json::array();
  for (const BoundHit& h : hits) {
    a.push_back({{"parameter", h.name},
                 {"bound", h.upper ? "upper" : "lower"},
                 {"value", h.value},
                 {"limit", h.bound}});
  }
  return a;
}

Json TuningJson(const AutotuneResult& a) {
  return Json{{"hand", a.hand_cost},
              {"tuned", a.tuned_cost},
              {"evaluations", a.evaluations},
              {"restart", a.restart},
              {"last_improvement", a.last_improvement}};
}

void CheckFreshOutput(const FairStudyOptions& o) {
  if (o.resume) return;
  try {
    OutputFolder::Check(o.out_dir, {});  // new or empty: a fresh run mixes with nothing
  } catch (const InputError& e) {
    throw InputError(
        e.file(), "",
        e.problem() + "; to continue an interrupted run there, add --resume");
  }
}

void CheckDisjointSeeds(const std::vector<std::uint64_t>& tuning_seeds,
                        const std::vector<std::uint64_t>& seeds, const std::string& field,
                        const std::string& source) {
  for (std::uint64_t s : seeds) {
    if (std::find(tuning_seeds.begin(), tuning_seeds.end(), s) != tuning_seeds.end()) {
      throw InputError(field.rfind("--", 0) == 0 ? "" : source, field,
                       "seed " + std::to_string(s) +
                           " is also a tuning seed (tuning.seeds): the evaluation "
                           "seeds must be disjoint from them");
    }
  }
}

std::vector<TuningRestarts> TuneRestarts(
    const std::vector<std::string>& names, std::size_t restarts,
    const std::vector<std::optional<ParameterSpace>>& spaces,
    const std::vector<std::filesystem::path>& logs, const std::vector<double>& margins,
    const std::vector<std::size_t>& order, const FairStudyOptions& o,
    const std::function<AutotuneResult(std::size_t, const AutotuneOptions&)>& tune) {
  std::vector<std::size_t> jobs = order;
  if (jobs.empty()) {
    jobs.resize(names.size() * restarts);
    std::iota(jobs.begin(), jobs.end(), std::size_t{0});
  }
  const std::vector<AutotuneResult> ran =
      RunJobs<AutotuneResult>(jobs.size(), o.threads, [&](std::size_t q) {
        const std::size_t j = jobs[q];
        const std::size_t i = j / restarts;
        AutotuneOptions a;
        a.controller = names[i];
        a.threads = 1;
        a.restart = static_cast<int>(j % restarts);
        a.log = RestartLog(logs[i], a.restart);
        a.resume = o.resume;
        a.space = spaces[i];
        a.budget_field = o.budget_field;
        AutotuneResult r = tune(i, a);
        if (o.progress) {
          o.progress("study fair: " + names[i] + " restart " + std::to_string(a.restart) +
                     " tuned, J " + NumberText(r.hand_cost) + " → " +
                     NumberText(r.tuned_cost) + " (best at evaluation " +
                     std::to_string(r.last_improvement) + " of " +
                     std::to_string(r.evaluations) + ")");
        }
        return r;
      });
  std::vector<AutotuneResult> all = ran;
  for (std::size_t q = 0; q < ran.size(); ++q) all[jobs[q]] = ran[q];
  std::vector<TuningRestarts> out;
  for (std::size_t i = 0; i < names.size(); ++i) {
    out.push_back(
        JudgeRestarts(std::vector<AutotuneResult>(
                          all.begin() + static_cast<std::ptrdiff_t>(i * restarts),
                          all.begin() + static_cast<std::ptrdiff_t>((i + 1) * restarts)),
                      margins[i]));
  }
  return out;
}

void KeepBetterWidened(AutotuneResult& tuning, const TuningRestarts& widened) {
  if (!(widened.Best().tuned_cost < tuning.tuned_cost)) return;
  const AutotuneResult original = tuning;
  tuning = widened.Best();
  tuning.hand = original.hand;
  tuning.hand_cost = original.hand_cost;
}

}  // namespace fair_internal
}  // namespace ampc
