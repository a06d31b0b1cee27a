#include "ampc/identification/lpv_identification.h"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>

#include "ampc/common/input_error.h"

namespace ampc {
namespace {

std::string Num(double v) {
  std::ostringstream s;
  s.precision(10);
  s << v;
  return s.str();
}

}  // namespace

std::vector<ScheduleSegment> SplitBySchedule(const Eigen::VectorXd& rho,
                                             double tolerance) {
  if (!(tolerance >= 0.0)) {
    throw std::invalid_argument("SplitBySchedule: tolerance must be >= 0");
  }
  if (rho.size() == 0) throw std::invalid_argument("SplitBySchedule: rho is empty");
  std::vector<ScheduleSegment> out;
  ScheduleSegment cur;
  cur.rho = rho(0);
  for (int k = 1; k <= rho.size(); ++k) {
    if (k == rho.size() || std::abs(rho(k) - cur.rho) > tolerance) {
      cur.end = k;
      out.push_back(cur);
      if (k < rho.size()) {
        cur = ScheduleSegment{};
        cur.begin = k;
        cur.rho = rho(k);
      }
    }
  }
  return out;
}

void LpvIdentificationSettings::Validate() const {
  fit.Validate();
  if (!(rho_tolerance >= 0.0) || !std::isfinite(rho_tolerance)) {
    throw std::invalid_argument("LpvIdentificationSettings: rho_tolerance must be >= 0");
  }
  if (min_segment_samples < 2 * fit.order + 1) {
    throw std::invalid_argument(
        "LpvIdentificationSettings: min_segment_samples must be >= 2·order + 1 = " +
        std::to_string(2 * fit.order + 1) + ", got " +
        std::to_string(min_segment_samples));
  }
  for (double r : rho_grid) {
    if (!std::isfinite(r)) {
      throw std::invalid_argument(
          "LpvIdentificationSettings: rho_grid holds a non-finite value");
    }
  }
}

LpvIdentificationResult IdentifyLpvModel(const LogData& log,
                                         const LpvIdentificationSettings& settings) {
  settings.Validate();
  LpvIdentificationResult result;
  result.fit_settings = settings.fit;
  result.segments = SplitBySchedule(log.rho, settings.rho_tolerance);

  // Group the long-enough segments by ρ value.
  struct Group {
    double rho;
    std::vector<int> segments;
  };
  std::vector<Group> groups;
  for (int s = 0; s < static_cast<int>(result.segments.size()); ++s) {
    ScheduleSegment& seg = result.segments[s];
    if (seg.samples() < settings.min_segment_samples) continue;
    seg.used = true;
    auto it = std::find_if(groups.begin(), groups.end(), [&](const Group& g) {
      return std::abs(g.rho - seg.rho) <= settings.rho_tolerance;
    });
    if (it == groups.end()) {
      groups.push_back({seg.rho, {s}});
    } else {
      it->segments.push_back(s);
    }
  }
  if (groups.empty()) {
    throw InputError(log.file, log.schedule_name,
                     "no segment of constant scheduling value has at least " +
                         std::to_string(settings.min_segment_samples) + " samples");
  }
  std::sort(groups.begin(), groups.end(),
            [](const Group& x, const Group& y) { return x.rho < y.rho; });

  std::vector<IdentifiedPoint> identified;
  std::vector<LpvPoint> lpv_points;
  for (const Group& g : groups) {
    std::vector<IoSegment> data;
    for (int s : g.segments) {
      const ScheduleSegment& seg = result.segments[s];
      data.push_back({log.u.middleRows(seg.begin, seg.samples()),
                      log.y.middleRows(seg.begin, seg.samples())});
    }
    IdentifiedPoint p;
    p.rho = g.rho;
    p.fit = FitLocalModel(data, log.ts, settings.fit);
    p.discrete = p.fit->model;
    p.segments = static_cast<int>(g.segments.size());
    lpv_points.push_back({g.rho, p.discrete, {}, {}});
    identified.push_back(std::move(p));
  }
  const LpvModel fitted("rho", lpv_points);

  if (settings.rho_grid.empty()) {
    result.points = std::move(identified);
  } else {
    std::vector<double> grid = settings.rho_grid;
    std::sort(grid.begin(), grid.end());
    const double lo = groups.front().rho, hi = groups.back().rho;
    for (std::size_t i = 0; i < grid.size(); ++i) {
      if (i > 0 && grid[i] - grid[i - 1] <= settings.rho_tolerance) {
        throw InputError(log.file, "rho grid", "value " + Num(grid[i]) + " is repeated");
      }
      const auto match = std::find_if(
          identified.begin(), identified.end(), [&](const IdentifiedPoint& p) {
            return std::abs(p.rho - grid[i]) <= settings.rho_tolerance;
          });
      if (match != identified.end()) {
        result.points.push_back(*match);
        continue;
      }
      if (grid[i] < lo || grid[i] > hi) {
        throw InputError(log.file, "rho grid",
                         "value " + Num(grid[i]) +
                             " kg is outside the identified range [" + Num(lo) + ", " +
                             Num(hi) + "] kg of the log");
      }
      IdentifiedPoint p;
      p.rho = grid[i];
      p.discrete = fitted.At(grid[i]);
      result.points.push_back(std::move(p));
    }
  }
  lpv_points.clear();
  for (IdentifiedPoint& p : result.points) {
    p.continuous = UndiscretizeZoh(p.discrete);
    lpv_points.push_back({p.rho, p.discrete, {}, {}});
  }
  result.model = LpvModel("rho", std::move(lpv_points));
  return result;
}

}  // namespace ampc
