#pragma once

/// @file
/// Numbers as text that reads back to the same double: the shortest decimal form that
/// round-trips (std::to_chars), for the YAML files the toolkit writes.

#include <charconv>
#include <string>
#include <system_error>
#include <vector>

namespace ampc {

/// The shortest text that parses back to exactly `value` ("0.1", "1e-05", "200").
inline std::string NumberText(double value) {
  char buf[32];
  const std::to_chars_result r = std::to_chars(buf, buf + sizeof buf, value);
  return r.ec == std::errc() ? std::string(buf, r.ptr) : std::string("nan");
}

/// A YAML flow list of numbers: "[1, 2.5, -3]".
inline std::string NumberListText(const std::vector<double>& values) {
  std::string s = "[";
  for (std::size_t i = 0; i < values.size(); ++i) {
    s += (i ? ", " : "") + NumberText(values[i]);
  }
  return s + "]";
}

}  // namespace ampc
