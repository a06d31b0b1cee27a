#pragma once

/// @file
/// The "did you mean" of an unknown key: the known name nearest to a typo.

#include <algorithm>
#include <string>
#include <vector>

namespace ampc {

/// Levenshtein distance between `a` and `b` (insertions, deletions, substitutions).
inline std::size_t EditDistance(const std::string& a, const std::string& b) {
  std::vector<std::size_t> row(b.size() + 1);
  for (std::size_t j = 0; j <= b.size(); ++j) row[j] = j;
  for (std::size_t i = 1; i <= a.size(); ++i) {
    std::size_t diagonal = row[0];
    row[0] = i;
    for (std::size_t j = 1; j <= b.size(); ++j) {
      const std::size_t up = row[j];
      row[j] = std::min({row[j] + 1, row[j - 1] + 1, diagonal + (a[i - 1] != b[j - 1])});
      diagonal = up;
    }
  }
  return row[b.size()];
}

/// The name of `known` nearest to `key`, when it is a near miss (distance below
/// |key|/3 + 2); "" otherwise.
template <typename Names>
std::string ClosestName(const std::string& key, const Names& known) {
  std::string closest;
  std::size_t best = key.size() / 3 + 2;
  for (const std::string& k : known) {
    const std::size_t d = EditDistance(key, k);
    if (d < best) {
      best = d;
      closest = k;
    }
  }
  return closest;
}

}  // namespace ampc
