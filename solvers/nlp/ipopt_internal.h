#pragma once

// Pieces shared by the two Ipopt backends (the QP TNLP in ipopt_solver.cc and the NLP
// adapter in nlp_solver.cc). Private to the solvers module: includes Ipopt headers.

#include <string>

#include <coin/IpIpoptApplication.hpp>

#include "ampc/solvers/qp/qp_solver.h"

namespace ampc::internal {

// Ipopt's infinite bound magnitude (its nlp_lower/upper_bound_inf options are set to
// ∓kIpoptInfinity); a bound at or beyond kQpInfinity is passed as twice this.
inline constexpr double kIpoptInfinity = 1e19;

// Maps a bound of the seam (|v| ≥ kQpInfinity or ±∞ means none) to Ipopt's convention.
inline double ToIpoptBound(double v) {
  if (v >= kQpInfinity) return 2.0 * kIpoptInfinity;
  if (v <= -kQpInfinity) return -2.0 * kIpoptInfinity;
  return v;
}

// An initialised Ipopt application with its banner suppressed and the given print level
// (0: silent). Returns nullptr (and a reason in *error) when Ipopt cannot be initialised.
Ipopt::SmartPtr<Ipopt::IpoptApplication> MakeIpoptApplication(int print_level,
                                                              std::string* error);

// Sets the options of a warm (or, with `warm` false, a cold) start on an application
// that persists across solves: a warm start begins at the given primal-dual point with
// small bound pushes and the initial barrier `warm_mu_init`; a cold one puts Ipopt's
// defaults back.
void SetIpoptStartOptions(Ipopt::OptionsList* options, bool warm,
                          double warm_mu_init = 1e-4);

// The QpStatus for an Ipopt return code. `time_up` tells that a user stop came from the
// wall-time check of the intermediate callback. A one-line reason goes to *message.
QpStatus StatusFromIpopt(Ipopt::ApplicationReturnStatus status, bool time_up,
                         std::string* message);

}  // namespace ampc::internal
