#include "ampc/core/systems/lpv_model.h"

#include <cmath>
#include <sstream>
#include <stdexcept>

namespace ampc {

LpvModel::LpvModel(std::string parameter_name, std::vector<LpvPoint> points)
    : parameter_name_(std::move(parameter_name)), points_(std::move(points)) {
  if (points_.empty()) throw std::invalid_argument("LpvModel: the grid is empty");
  const StateSpace& first = points_.front().model;
  for (std::size_t i = 0; i < points_.size(); ++i) {
    const LpvPoint& p = points_[i];
    p.model.Validate();
    if (!std::isfinite(p.rho)) {
      throw std::invalid_argument("LpvModel: grid point " + std::to_string(i) +
                                  " has a non-finite " + parameter_name_);
    }
    if (i > 0 && !(p.rho > points_[i - 1].rho)) {
      throw std::invalid_argument("LpvModel: grid of " + parameter_name_ +
                                  " is not strictly increasing at point " +
                                  std::to_string(i));
    }
    if (p.model.nx() != first.nx() || p.model.nu() != first.nu() ||
        p.model.ny() != first.ny()) {
      throw std::invalid_argument("LpvModel: model at point " + std::to_string(i) +
                                  " has sizes that differ from point 0");
    }
    if (p.model.ts != first.ts) {
      throw std::invalid_argument("LpvModel: model at point " + std::to_string(i) +
                                  " has a different sample time from point 0");
    }
  }
}

std::vector<double> LpvModel::grid() const {
  std::vector<double> g;
  g.reserve(points_.size());
  for (const LpvPoint& p : points_) g.push_back(p.rho);
  return g;
}

StateSpace LpvModel::At(double rho, Extrapolation extrapolation) const {
  StateSpace out;
  AtInto(rho, &out, extrapolation);
  return out;
}

void LpvModel::AtInto(double rho, StateSpace* out, Extrapolation extrapolation) const {
  if (points_.empty()) throw std::logic_error("LpvModel::At on an empty model");
  const double lo = points_.front().rho;
  const double hi = points_.back().rho;
  if (!std::isfinite(rho) ||
      ((rho < lo || rho > hi) && extrapolation == Extrapolation::kError)) {
    std::ostringstream s;
    s << "LpvModel: " << parameter_name_ << " = " << rho << " is outside the grid [" << lo
      << ", " << hi << "]";
    throw std::out_of_range(s.str());
  }
  if (points_.size() == 1) {
    *out = points_.front().model;
    return;
  }
  if (extrapolation == Extrapolation::kClamp) rho = std::min(std::max(rho, lo), hi);
  // Segment i covers [rho_i, rho_{i+1}]; the end segments extend outwards.
  std::size_t i = 0;
  while (i + 2 < points_.size() && rho > points_[i + 1].rho) ++i;
  const StateSpace& a = points_[i].model;
  const StateSpace& b = points_[i + 1].model;
  const double s = (rho - points_[i].rho) / (points_[i + 1].rho - points_[i].rho);
  out->A = (1.0 - s) * a.A + s * b.A;
  out->B = (1.0 - s) * a.B + s * b.B;
  out->C = (1.0 - s) * a.C + s * b.C;
  out->D = (1.0 - s) * a.D + s * b.D;
  out->ts = a.ts;
}

}  // namespace ampc
