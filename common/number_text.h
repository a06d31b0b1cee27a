#pragma once

/// @file
/// Numbers as text, the one place the toolkit formats them: the shortest decimal form
/// that round-trips (std::to_chars) for the YAML files it writes, the round-trip form
/// with fixed notation for moderate magnitudes (LPV files, traces), a given number of
/// significant digits for messages, and the report's table form.

#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstdlib>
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

/// The shortest of %.15g, %.16g and %.17g that parses back to exactly `value`:
/// fixed notation up to 15 digits ("100000", "0.0001"), where NumberText may use an
/// exponent.
inline std::string RoundTripText(double value) {
  char buf[40];
  for (int precision = 15; precision <= 17; ++precision) {
    std::snprintf(buf, sizeof buf, "%.*g", precision, value);
    if (std::strtod(buf, nullptr) == value) break;
  }
  return buf;
}

/// `value` with at most `digits` significant digits, as printf's %g (and a default
/// std::ostream of that precision) writes it: "0.3333", "1e+06", "inf".
inline std::string SignificantText(double value, int digits) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*g", digits, value);
  return buf;
}

/// A number for a report table: "—" if not finite, 3.142e-04 style below 1e-3 and from
/// 1e5 on (zero excepted), else 4 significant digits.
inline std::string TableNumberText(double value) {
  if (!std::isfinite(value)) return "—";
  char buf[64];
  const double a = std::abs(value);
  if (a != 0.0 && (a < 1e-3 || a >= 1e5)) {
    std::snprintf(buf, sizeof buf, "%.3e", value);
  } else {
    std::snprintf(buf, sizeof buf, "%.4g", value);
  }
  return buf;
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
