#pragma once

/// @file
/// The pieces the robot's fair study and the any-plant fair study share: number text,
/// fair.json fragments, the input checks and the parallel restarts of the searches.

#include <cstdint>
#include <filesystem>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "ampc/studies/tuning/fair_study.h"

namespace ampc {
namespace fair_internal {

/// The JSON type of fair.json (keys in insertion order).
using Json = nlohmann::ordered_json;

/// `v` rounded to 4 significant digits, as text.
std::string Sig(double v);

/// The seeds as a comma-separated list.
std::string SeedsText(const std::vector<std::uint64_t>& seeds);

/// The sample statistics as fair.json holds them (n, mean, std, ci95).
Json StatsJson(const SampleStats& s);

/// The parameters at a bound as fair.json holds them.
Json BoundsJson(const std::vector<BoundHit>& hits);

/// The hand-tuned and tuned cost of a search and where it found its best, as fair.json
/// holds them.
Json TuningJson(const AutotuneResult& a);

/// Throws unless `o.out_dir` is new or empty, or `o.resume` is set.
void CheckFreshOutput(const FairStudyOptions& o);

/// Throws when one of `seeds` (read from `field` of `source`) is also a tuning seed.
void CheckDisjointSeeds(const std::vector<std::uint64_t>& tuning_seeds,
                        const std::vector<std::uint64_t>& seeds, const std::string& field,
                        const std::string& source);

/// Runs `names.size() * restarts` searches on `o.threads` threads in the order `order`
/// (all when empty), `tune(i, options)` searching controller `i`, and groups them into
/// the restarts of each controller judged with `margins[i]`.
std::vector<TuningRestarts> TuneRestarts(
    const std::vector<std::string>& names, std::size_t restarts,
    const std::vector<std::optional<ParameterSpace>>& spaces,
    const std::vector<std::filesystem::path>& logs, const std::vector<double>& margins,
    const std::vector<std::size_t>& order, const FairStudyOptions& o,
    const std::function<AutotuneResult(std::size_t, const AutotuneOptions&)>& tune);

/// Takes the widened search's best as `tuning` when it is lower, keeping the first
/// search's hand-tuned start and cost.
void KeepBetterWidened(AutotuneResult& tuning, const TuningRestarts& widened);

/// The searches again, in a box widened `widen` times on the sides where the best of
/// `first` ended at a bound, from that best (`config_of(i, best)`), run by `tune_all`
/// (configs, names, spaces, logs); one entry per controller, empty where none ran.
template <typename Config, typename ConfigOf, typename TuneAll>
std::vector<std::optional<TuningRestarts>> WidenedSearches(
    const std::vector<std::string>& names, const std::vector<TuningRestarts>& first,
    double widen, const std::filesystem::path& tuned_dir, const ConfigOf& config_of,
    const TuneAll& tune_all) {
  std::vector<std::optional<TuningRestarts>> out(names.size());
  std::vector<Config> configs;
  std::vector<std::string> wnames;
  std::vector<std::optional<ParameterSpace>> spaces;
  std::vector<std::filesystem::path> wlogs;
  std::vector<std::size_t> which;
  for (std::size_t i = 0; i < names.size(); ++i) {
    const AutotuneResult& best = first[i].Best();
    if (best.at_bound.empty()) continue;
    configs.push_back(config_of(i, best));
    wnames.push_back(names[i]);
    spaces.emplace_back(WidenedSpace(best.space, best.at_bound, widen));
    wlogs.push_back(tuned_dir / (names[i] + ".widened.yaml.evaluations.csv"));
    which.push_back(i);
  }
  if (wnames.empty()) return out;
  const std::vector<TuningRestarts> again = tune_all(configs, wnames, spaces, wlogs);
  for (std::size_t j = 0; j < which.size(); ++j) out[which[j]] = again[j];
  return out;
}

}  // namespace fair_internal
}  // namespace ampc
