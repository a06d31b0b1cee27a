#pragma once

// What the robot's autotune and the any plant autotune share: running the restarts and
// the comment block above a tuned study file. Private to the studies module (not
// installed).

#include <functional>
#include <string>
#include <vector>

#include "ampc/common/input_error.h"
#include "ampc/studies/tuning/autotune.h"

namespace ampc::tuning_internal {

/// Runs `run` once per restart k < `restarts` (its log at RestartLog(options.log, k)) and
/// judges the results' agreement within `margin`.
TuningRestarts RunRestarts(
    int restarts, double margin, const AutotuneOptions& options,
    const std::function<AutotuneResult(const AutotuneOptions&)>& run);

/// A cost that overflows (weights too large for the metrics): bad input for the whole
/// run, never one failed candidate.
class CostOverflow : public InputError {
 public:
  using InputError::InputError;
};

/// The cost over the seeds from their "cost\nwhy" texts: the worst or the mean as
/// `robust` says; `failure` (when given) gets the first reason that is not empty.
/// @throws CostOverflow when a run's cost or their sum is not finite.
double CombineCosts(const std::vector<std::string>& texts, const std::string& robust,
                    std::string* failure);

/// The comment lines above a tuned study file: the run (`on`: where it ran), the cost
/// (`cost`: its formula), the result and the parameters at a search bound.
std::string TunedHeader(const AutotuneResult& result, const TuningSettings& t,
                        const std::string& on, const std::string& cost);

}  // namespace ampc::tuning_internal
