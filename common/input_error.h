#pragma once

/// @file
/// The error thrown for bad user input (a file, a field, a value): the `ampc` command
/// reports it in one line and exits with status 2.

#include <stdexcept>
#include <string>

namespace ampc {

/// Bad input from a user-supplied file or option. what() reads
/// "FILE: FIELD: PROBLEM" (parts that do not apply are left out).
class InputError : public std::runtime_error {
 public:
  /// @param file the file (or option) the input came from; may be empty.
  /// @param field the field, key or column; may be empty.
  /// @param problem what is wrong, in a few words.
  InputError(const std::string& file, const std::string& field,
             const std::string& problem)
      : std::runtime_error(Compose(file, field, problem)),
        file_(file),
        field_(field),
        problem_(problem) {}

  const std::string& file() const { return file_; }        ///< The file or option.
  const std::string& field() const { return field_; }      ///< The field, key or column.
  const std::string& problem() const { return problem_; }  ///< What is wrong.

 private:
  static std::string Compose(const std::string& file, const std::string& field,
                             const std::string& problem) {
    std::string s;
    if (!file.empty()) s += file + ": ";
    if (!field.empty()) s += field + ": ";
    return s + problem;
  }

  std::string file_;
  std::string field_;
  std::string problem_;
};

}  // namespace ampc
