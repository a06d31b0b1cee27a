#pragma once

/// @file
/// Constants shared by the models tests (one definition, so the tests also build as one
/// unity translation unit).

#include <cmath>

namespace ampc {

inline constexpr double kDeg = M_PI / 180.0;  ///< One degree, rad.

}  // namespace ampc
