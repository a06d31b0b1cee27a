#pragma once

// Key paths into a study's YAML ("plant.mass", "scenario.events.0.at": map keys and
// list indices joined by '.') and the grid, Monte Carlo and summary helpers that the
// robot's sweep and the any plant sweep share. Private to the studies module (not
// installed).

#include <cstddef>
#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include <yaml-cpp/yaml.h>
#include <nlohmann/json.hpp>

#include "ampc/common/input_error.h"
#include "ampc/common/yaml_fields_internal.h"
#include "ampc/studies/sweeps/sweep.h"

namespace ampc::sweep_internal {

/// How SetAt treats a map key that the path names but the YAML lacks.
enum class MissingKeys { kRefuse, kAdd };

/// The segments of `key` split at '.'.
std::vector<std::string> SplitKey(const std::string& key);

/// The list index that `segment` spells (at most six digits), or nullopt.
std::optional<std::size_t> IndexOf(const std::string& segment);

/// Sets the node at `key` of `root` to `value`; false when a list index is out of range,
/// the path runs through a scalar, or (with MissingKeys::kRefuse) a map key is missing.
bool SetAt(YAML::Node root, const std::string& key, const YAML::Node& value,
           MissingKeys missing = MissingKeys::kRefuse);

/// A scalar's text, any other node in YAML flow style.
std::string FlowText(const YAML::Node& node);

/// The (key, value) pairs of grid cell `cell` (the last axis varies fastest).
std::vector<std::pair<std::string, std::string>> CellValues(
    const std::vector<SweepAxis>& grid, std::size_t cell);

/// The cells of `grid` (the product of its axes' value counts), saturated at the largest
/// std::size_t instead of wrapping.
std::size_t SweepCells(const std::vector<SweepAxis>& grid);

/// Refuses a sweep of more than kMaxSweepRuns runs (cells × draws × controllers).
/// @throws InputError naming `file` and the field "grid".
void CheckSweepRuns(std::size_t cells, std::size_t draws, std::size_t controllers,
                    const std::string& file);

/// The values of grid axis `field` as flow text; InputError when `values` is not a
/// non-empty list or lists a value twice.
std::vector<std::string> AxisValues(const YAML::Node& values, const std::string& file,
                                    const std::string& field);

/// The axes of a sweep's `grid` section over the study `full`; InputError (with
/// `no_such_key` as the problem when SetAt with `missing` cannot reach a key path).
std::vector<SweepAxis> ParseGrid(const YAML::Node& node, const std::string& file,
                                 const YAML::Node& full, MissingKeys missing,
                                 const std::string& no_such_key);

/// A grid value in summary.json: a number when the text is one, else the text.
nlohmann::ordered_json ValueJson(const std::string& text);

/// The grid of summary.json: per axis its key and its values.
nlohmann::ordered_json GridJson(const std::vector<SweepAxis>& grid);

/// The values of grid cell `cell` in summary.json, by key.
nlohmann::ordered_json CellValuesJson(const std::vector<SweepAxis>& grid,
                                      std::size_t cell);

/// Per metric of `names`, the statistics of its samples in `metrics` (null when none).
nlohmann::ordered_json MetricStatsJson(
    const std::map<std::string, std::vector<double>>& metrics,
    const std::vector<std::string>& names);

/// Reads the draws, seed and noise_seeds of a monte_carlo section into `mc` (after
/// rejecting keys other than those and plant); the caller reads the plant spreads.
template <typename MonteCarlo>
void ParseDraws(const YAML::Node& node, const std::string& file, MonteCarlo* mc) {
  yaml::RejectUnknownKeys(node, {"draws", "seed", "noise_seeds", "plant"}, file,
                          "monte_carlo");
  if (!node["draws"]) throw InputError(file, "monte_carlo.draws", "missing");
  mc->draws = yaml::As<int>(node["draws"], file, "monte_carlo.draws", "an integer");
  if (mc->draws < 1 || mc->draws > 1000000) {
    throw InputError(file, "monte_carlo.draws", "must be in 1 … 1000000");
  }
  if (node["seed"]) {
    mc->seed = yaml::As<std::uint64_t>(node["seed"], file, "monte_carlo.seed",
                                       "a non-negative integer");
  }
  if (node["noise_seeds"]) {
    mc->noise_seeds = yaml::As<bool>(node["noise_seeds"], file, "monte_carlo.noise_seeds",
                                     "true or false");
  }
}

}  // namespace ampc::sweep_internal
