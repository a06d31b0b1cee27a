#include "ampc/identification/lpv_identification.h"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>

#include "ampc/common/input_error.h"
#include "ampc/common/number_text.h"

namespace ampc {
namespace {

// " UNIT" of ρ for messages ("" when it has none).
std::string Unit(const LogData& log) {
  return log.schedule_unit.empty() ? "" : " " + log.schedule_unit;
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

std::vector<ScheduleGroup> GroupBySchedule(std::vector<ScheduleSegment>* segments,
                                           double tolerance, int min_samples) {
  std::vector<ScheduleGroup> groups;
  for (int s = 0; s < static_cast<int>(segments->size()); ++s) {
    ScheduleSegment& seg = (*segments)[static_cast<std::size_t>(s)];
    seg.used = seg.samples() >= min_samples;
    if (!seg.used) continue;
    auto it = std::find_if(groups.begin(), groups.end(), [&](const ScheduleGroup& g) {
      return std::abs(g.rho - seg.rho) <= tolerance;
    });
    if (it == groups.end()) {
      groups.push_back({seg.rho, {s}});
    } else {
      it->segments.push_back(s);
    }
  }
  std::sort(groups.begin(), groups.end(),
            [](const ScheduleGroup& x, const ScheduleGroup& y) { return x.rho < y.rho; });
  return groups;
}

LogSplit HoldOut(const LogData& log, double fraction, double tolerance, int min_samples,
                 int min_held_out) {
  if (!(fraction >= 0.0 && fraction <= 0.9)) {
    throw std::invalid_argument("HoldOut: fraction must be in [0, 0.9], got " +
                                SignificantText(fraction, 10));
  }
  LogSplit split;
  std::vector<int> keep;  // sample indices of the fitted part
  for (const ScheduleSegment& seg : SplitBySchedule(log.rho, tolerance)) {
    int head = seg.samples();
    const int split_at = static_cast<int>(std::lround((1.0 - fraction) * seg.samples()));
    if (fraction > 0.0 && seg.samples() >= min_samples &&
        seg.samples() - split_at >= std::max(1, min_held_out) &&
        split_at >= min_samples) {
      head = split_at;
      const int tail = seg.samples() - head;
      split.held_out.push_back({seg.rho,
                                {log.u.middleRows(seg.begin + head, tail),
                                 log.y.middleRows(seg.begin + head, tail)}});
    }
    for (int k = seg.begin; k < seg.begin + head; ++k) keep.push_back(k);
  }
  LogData& f = split.fit;
  f.file = log.file;
  f.ts = log.ts;
  f.input_names = log.input_names;
  f.output_names = log.output_names;
  f.schedule_name = log.schedule_name;
  f.schedule_unit = log.schedule_unit;
  const int n = static_cast<int>(keep.size());
  f.t.resize(n);
  f.u.resize(n, log.u.cols());
  f.y.resize(n, log.y.cols());
  f.rho.resize(n);
  for (int i = 0; i < n; ++i) {
    f.t(i) = log.t(keep[static_cast<std::size_t>(i)]);
    f.u.row(i) = log.u.row(keep[static_cast<std::size_t>(i)]);
    f.y.row(i) = log.y.row(keep[static_cast<std::size_t>(i)]);
    f.rho(i) = log.rho(keep[static_cast<std::size_t>(i)]);
  }
  return split;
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

  const std::vector<ScheduleGroup> groups = GroupBySchedule(
      &result.segments, settings.rho_tolerance, settings.min_segment_samples);
  if (groups.empty()) {
    throw InputError(log.file, log.schedule_name,
                     "no segment of constant scheduling value has at least " +
                         std::to_string(settings.min_segment_samples) + " samples");
  }

  std::vector<IdentifiedPoint> identified;
  std::vector<LpvPoint> lpv_points;
  for (const ScheduleGroup& g : groups) {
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
        throw InputError(log.file, "rho grid",
                         "value " + SignificantText(grid[i], 10) + " is repeated");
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
                         "value " + SignificantText(grid[i], 10) + Unit(log) +
                             " is outside the identified range [" +
                             SignificantText(lo, 10) + ", " + SignificantText(hi, 10) +
                             "]" + Unit(log) + " of the log");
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

LpvFile IdentifiedLpvFile(const LpvIdentificationResult& result, const LogData& log) {
  LpvFile file;
  file.parameter = result.model.parameter_name();
  file.ts = result.model.ts();
  file.source = "ampc identify --model blackbox: ARMAX of order " +
                std::to_string(result.fit_settings.order) +
                " per output in observer canonical form, " +
                to_string(result.fit_settings.form) + " predictor, from " + log.file;
  file.inputs = log.input_names;
  file.outputs = log.output_names;
  for (const IdentifiedPoint& p : result.points) {
    LpvFilePoint q;
    q.rho = p.rho;
    q.discrete = p.discrete;
    if (p.continuous.ok) q.continuous = p.continuous.model;
    q.x_op = Eigen::VectorXd::Zero(p.discrete.nx());
    q.u_op = Eigen::VectorXd::Zero(p.discrete.nu());
    if (p.fit) {
      const LocalModelFit& f = *p.fit;
      q.innovation_gain = f.K;
      q.fit["samples"] = f.samples;
      q.fit["segments"] = p.segments;
      q.fit["parameters"] = f.parameters;
      for (std::size_t o = 0; o < f.outputs.size(); ++o) {
        const std::string& name = log.output_names.at(o);
        q.fit[name + ".fit_percent"] = f.outputs[o].fit_percent;
        q.fit[name + ".residual_rms"] = f.outputs[o].residual_rms;
      }
    } else {
      q.note = "interpolated linearly in rho between identified points";
    }
    if (!p.continuous.ok) {
      q.note +=
          (q.note.empty() ? "" : "; ") + ("no continuous model: " + p.continuous.reason);
    }
    file.points.push_back(std::move(q));
  }
  return file;
}

}  // namespace ampc
