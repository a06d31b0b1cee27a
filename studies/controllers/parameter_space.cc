#include "ampc/studies/controllers/parameter_space.h"

#include <cmath>
#include <stdexcept>

namespace ampc {

ParameterSpace::ParameterSpace(std::vector<Parameter> parameters)
    : parameters_(std::move(parameters)) {
  for (std::size_t i = 0; i < parameters_.size(); ++i) {
    const Parameter& p = parameters_[i];
    for (std::size_t j = 0; j < i; ++j) {
      if (parameters_[j].name == p.name) {
        throw std::invalid_argument("parameter '" + p.name + "' is listed twice");
      }
    }
    if (!(std::isfinite(p.lower) && std::isfinite(p.upper) && p.lower < p.upper &&
          p.lower <= p.default_value && p.default_value <= p.upper)) {
      throw std::invalid_argument("parameter '" + p.name +
                                  "': the bounds must be finite, lower < upper, and hold "
                                  "the default");
    }
    if (p.log_scale && !(p.lower > 0.0 || p.upper < 0.0)) {
      throw std::invalid_argument("parameter '" + p.name +
                                  "': a log scale needs bounds of one sign, not 0");
    }
  }
}

Eigen::VectorXd ParameterSpace::Defaults() const {
  Eigen::VectorXd v(static_cast<Eigen::Index>(parameters_.size()));
  for (std::size_t i = 0; i < parameters_.size(); ++i) {
    v(static_cast<Eigen::Index>(i)) = parameters_[i].default_value;
  }
  return v;
}

std::optional<std::size_t> ParameterSpace::IndexOf(std::string_view name) const {
  for (std::size_t i = 0; i < parameters_.size(); ++i) {
    if (parameters_[i].name == name) return i;
  }
  return std::nullopt;
}

ParameterSpace ParameterSpace::Subset(const std::vector<std::string>& names) const {
  std::vector<Parameter> subset;
  for (const std::string& name : names) {
    const std::optional<std::size_t> i = IndexOf(name);
    if (!i) throw std::invalid_argument("'" + name + "' is not a tunable parameter");
    subset.push_back(parameters_[*i]);
  }
  return ParameterSpace(std::move(subset));
}

namespace {

// The coordinate a parameter is searched in: x, or log|x| on a log scale.
double Coordinate(const Parameter& p, double x) {
  return p.log_scale ? std::log(std::abs(x)) : x;
}

}  // namespace

Eigen::VectorXd ParameterSpace::ToUnit(const Eigen::VectorXd& values) const {
  if (values.size() != static_cast<Eigen::Index>(parameters_.size())) {
    throw std::invalid_argument("ParameterSpace::ToUnit: expected " +
                                std::to_string(parameters_.size()) + " values");
  }
  Eigen::VectorXd unit(values.size());
  for (std::size_t i = 0; i < parameters_.size(); ++i) {
    const Parameter& p = parameters_[i];
    const auto k = static_cast<Eigen::Index>(i);
    const double lo = Coordinate(p, p.lower), hi = Coordinate(p, p.upper);
    unit(k) = (Coordinate(p, values(k)) - lo) / (hi - lo);
  }
  return unit;
}

Eigen::VectorXd ParameterSpace::FromUnit(const Eigen::VectorXd& unit) const {
  if (unit.size() != static_cast<Eigen::Index>(parameters_.size())) {
    throw std::invalid_argument("ParameterSpace::FromUnit: expected " +
                                std::to_string(parameters_.size()) + " values");
  }
  Eigen::VectorXd values(unit.size());
  for (std::size_t i = 0; i < parameters_.size(); ++i) {
    const Parameter& p = parameters_[i];
    const auto k = static_cast<Eigen::Index>(i);
    const double lo = Coordinate(p, p.lower), hi = Coordinate(p, p.upper);
    const double c = lo + unit(k) * (hi - lo);
    double x = p.log_scale ? std::copysign(std::exp(c), p.lower) : c;
    if (p.integer) x = std::round(x);
    values(k) = x;
  }
  return values;
}

}  // namespace ampc
