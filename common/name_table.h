#pragma once

/// @file
/// A thread-safe table of named rows (plants, controllers): built-in rows first, rows
/// registered at run time after them, and the "unknown ... (known: ...)" error text.

#include <cstddef>
#include <functional>
#include <memory>
#include <mutex>
#include <stdexcept>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "ampc/common/closest_name.h"

namespace ampc {

/// `names` joined with ", ".
inline std::string JoinNames(const std::vector<std::string>& names) {
  std::string list;
  for (const std::string& n : names) list += (list.empty() ? "" : ", ") + n;
  return list;
}

/// "unknown KIND 'NAME'" with a "did you mean" when `suggest` and a near miss, then
/// " (known: ...)".
inline std::string UnknownNameText(const std::string& kind, const std::string& name,
                                   const std::vector<std::string>& known, bool suggest) {
  const std::string closest = suggest ? ClosestName(name, known) : std::string();
  return "unknown " + kind + " '" + name + "'" +
         (closest.empty() ? "" : " (did you mean '" + closest + "'?)") +
         " (known: " + JoinNames(known) + ")";
}

/// Rows of `Definition` (a struct with a `name`) under a mutex; `kind` names them in
/// errors ("plant", "controller").
template <typename Definition>
class NameTable {
 public:
  /// A table of `kind` whose rows pass `check` before they are added, holding the
  /// `builtin` rows first (they cannot be replaced).
  NameTable(std::string kind, std::function<void(const Definition&)> check,
            std::vector<Definition> builtin)
      : kind_(std::move(kind)), check_(std::move(check)) {
    for (Definition& d : builtin) Add(std::move(d));
    builtin_ = rows_.size();
  }

  /// Adds `d`; throws std::invalid_argument when its name is taken.
  void Add(Definition d) {
    check_(d);
    std::lock_guard<std::mutex> lock(mutex_);
    for (const auto& row : rows_) {
      if (row->name == d.name) {
        throw std::invalid_argument(kind_ + " '" + d.name + "' is already registered");
      }
    }
    rows_.push_back(std::make_shared<const Definition>(std::move(d)));
  }

  /// Adds `d` or replaces the row of its name; a built-in row cannot be replaced.
  void Replace(Definition d) {
    check_(d);
    std::lock_guard<std::mutex> lock(mutex_);
    for (std::size_t i = 0; i < rows_.size(); ++i) {
      if (rows_[i]->name != d.name) continue;
      if (i < builtin_) {
        throw std::invalid_argument(kind_ + " '" + d.name +
                                    "' is built in and cannot be replaced");
      }
      rows_[i] = std::make_shared<const Definition>(std::move(d));
      return;
    }
    rows_.push_back(std::make_shared<const Definition>(std::move(d)));
  }

  /// The row named `name`, or null.
  std::shared_ptr<const Definition> Find(std::string_view name) const {
    std::lock_guard<std::mutex> lock(mutex_);
    for (const auto& row : rows_) {
      if (row->name == name) return row;
    }
    return nullptr;
  }

  /// The names of the rows, in table order.
  std::vector<std::string> Names() const {
    std::lock_guard<std::mutex> lock(mutex_);
    std::vector<std::string> names;
    for (const auto& row : rows_) names.push_back(row->name);
    return names;
  }

 private:
  std::string kind_;
  std::function<void(const Definition&)> check_;
  mutable std::mutex mutex_;
  std::vector<std::shared_ptr<const Definition>> rows_;
  std::size_t builtin_ = 0;
};

}  // namespace ampc
