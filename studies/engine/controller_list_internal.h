#pragma once

// The `controllers:` list of a study file, read the one way the robot's study and the
// any plant study read it. Private to the studies module (not installed).

#include <string>
#include <vector>

#include <yaml-cpp/yaml.h>

namespace ampc {

/// The registered controller names that `list` gives; InputError when it is not a
/// non-empty list, names an unknown controller or lists one twice, or (with
/// `cascades_only`, the robot's study) names a row that runs on the plant table only.
std::vector<std::string> ParseControllerList(const YAML::Node& list,
                                             const std::string& file,
                                             bool cascades_only = false);

}  // namespace ampc
