#include "ampc/identification/detrend.h"

#include <cmath>

#include "ampc/identification/lpv_identification.h"

namespace ampc {

std::vector<SegmentMeans> RemoveSegmentMeans(LogData* log, double tolerance) {
  std::vector<SegmentMeans> out;
  for (const ScheduleSegment& s : SplitBySchedule(log->rho, tolerance)) {
    SegmentMeans m;
    m.begin = s.begin;
    m.end = s.end;
    m.rho = s.rho;
    m.u_mean = log->u.middleRows(s.begin, s.samples()).colwise().mean().transpose();
    m.y_mean = log->y.middleRows(s.begin, s.samples()).colwise().mean().transpose();
    log->u.middleRows(s.begin, s.samples()).rowwise() -= m.u_mean.transpose();
    log->y.middleRows(s.begin, s.samples()).rowwise() -= m.y_mean.transpose();
    out.push_back(std::move(m));
  }
  return out;
}

Eigen::VectorXd OperatingPointAt(const std::vector<SegmentMeans>& means, double rho,
                                 double tolerance, bool inputs) {
  Eigen::VectorXd sum;
  double n = 0.0;
  for (const SegmentMeans& m : means) {
    if (std::abs(m.rho - rho) > tolerance) continue;
    const Eigen::VectorXd& v = inputs ? m.u_mean : m.y_mean;
    if (sum.size() == 0) sum = Eigen::VectorXd::Zero(v.size());
    sum += (m.end - m.begin) * v;
    n += m.end - m.begin;
  }
  return n > 0.0 ? Eigen::VectorXd(sum / n) : Eigen::VectorXd();
}

}  // namespace ampc
