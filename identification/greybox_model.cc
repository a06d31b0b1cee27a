#include "ampc/identification/greybox_model.h"

#include <cmath>
#include <limits>
#include <memory>
#include <stdexcept>
#include <utility>
#include <vector>

#include <ceres/ceres.h>

#include "ampc/common/input_error.h"
#include "ampc/core/estimation/kalman.h"
#include "ampc/core/systems/discretize.h"
#include "ceres_log_internal.h"

namespace ampc {
namespace {

constexpr int kNx = 4;
constexpr int kNy = 2;
constexpr int kNq = 4;  // log M_t, log p, log J, b_x

double ValueOf(double x) { return x; }
template <typename J, int N>
double ValueOf(const ceres::Jet<J, N>& x) {
  return x.a;
}

// Continuous A (4 × 4) and B (4 × 1) of the file comment from q = (log M_t, log p,
// log J, b_x).
template <typename T>
void ContinuousMatrices(const T* q, double R, double g, Eigen::Matrix<T, kNx, kNx>* A,
                        Eigen::Matrix<T, kNx, 1>* B) {
  using std::exp;
  const T Mt = exp(q[0]), p = exp(q[1]), J = exp(q[2]), b = q[3];
  const T det = Mt * J - p * p;
  A->setZero();
  (*A)(0, 2) = T(1.0);
  (*A)(1, 3) = T(1.0);
  (*A)(2, 1) = -p * p * g / det;
  (*A)(2, 2) = -J * b / det;
  (*A)(3, 1) = Mt * p * g / det;
  (*A)(3, 2) = p * b / det;
  B->setZero();
  (*B)(2) = J / (R * det);
  (*B)(3) = -p / (R * det);
}

// Zero-order hold of (A, B) over ts: exp([[A, B], [0, 0]] ts) by scaling and squaring
// of a 14-term Taylor series (only + and ×, so Jets pass through).
template <typename T>
void Zoh(const Eigen::Matrix<T, kNx, kNx>& A, const Eigen::Matrix<T, kNx, 1>& B,
         double ts, Eigen::Matrix<T, kNx, kNx>* Ad, Eigen::Matrix<T, kNx, 1>* Bd) {
  using M5 = Eigen::Matrix<T, kNx + 1, kNx + 1>;
  M5 m = M5::Zero();
  m.template topLeftCorner<kNx, kNx>() = A * T(ts);
  m.template topRightCorner<kNx, 1>() = B * T(ts);
  double norm = 0.0;
  for (int i = 0; i < kNx + 1; ++i) {
    double row = 0.0;
    for (int j = 0; j < kNx + 1; ++j) row += std::abs(ValueOf(m(i, j)));
    norm = std::max(norm, row);
  }
  const int squarings =
      norm > 0.5 ? static_cast<int>(std::ceil(std::log2(norm / 0.5))) : 0;
  m *= T(std::ldexp(1.0, -squarings));
  M5 e = M5::Identity(), term = M5::Identity();
  for (int k = 1; k <= 14; ++k) {
    term = (term * m) * T(1.0 / k);
    e += term;
  }
  for (int s = 0; s < squarings; ++s) e = (e * e).eval();
  *Ad = e.template topLeftCorner<kNx, kNx>();
  *Bd = e.template topRightCorner<kNx, 1>();
}

// Weighted one-step prediction errors over one segment. Parameter blocks: q (4),
// K (8, column-major 4 × 2), x0 (4).
class GreyBoxPredictionError {
 public:
  // K = K̃ ⊙ kscale: the parameters K̃ are of order one (a well-scaled Jacobian).
  GreyBoxPredictionError(Eigen::VectorXd u, Eigen::MatrixXd y, Eigen::Vector2d w,
                         Eigen::Matrix<double, kNx, kNy> kscale, double ts, double R,
                         double g)
      : u_(std::move(u)),
        y_(std::move(y)),
        w_(w),
        kscale_(kscale),
        ts_(ts),
        R_(R),
        g_(g) {}

  template <typename T>
  bool operator()(T const* const* p, T* residuals) const {
    using std::isfinite;
    Eigen::Matrix<T, kNx, kNx> A, Ad;
    Eigen::Matrix<T, kNx, 1> B, Bd;
    ContinuousMatrices(p[0], R_, g_, &A, &B);
    Zoh(A, B, ts_, &Ad, &Bd);
    const Eigen::Matrix<T, kNx, kNy> K =
        Eigen::Map<const Eigen::Matrix<T, kNx, kNy>>(p[1]).cwiseProduct(
            kscale_.template cast<T>());
    Eigen::Matrix<T, kNx, 1> x = Eigen::Map<const Eigen::Matrix<T, kNx, 1>>(p[2]);
    Eigen::Matrix<T, kNy, 1> e;
    for (Eigen::Index t = 0; t < y_.rows(); ++t) {
      e(0) = T(y_(t, 0)) - x(0);
      e(1) = T(y_(t, 1)) - x(1);
      if (!isfinite(e(0)) || !isfinite(e(1))) return false;  // diverged: reject
      residuals[2 * t] = T(w_(0)) * e(0);
      residuals[2 * t + 1] = T(w_(1)) * e(1);
      x = (Ad * x + Bd * T(u_(t)) + K * e).eval();
    }
    return true;
  }

 private:
  Eigen::VectorXd u_;
  Eigen::MatrixXd y_;
  Eigen::Vector2d w_;
  Eigen::Matrix<double, kNx, kNy> kscale_;
  double ts_, R_, g_;
};

PendulumParameters FromQ(const double* q, const PendulumParameters& known) {
  PendulumParameters p = known;
  p.total_mass = std::exp(q[0]);
  p.mass_length = std::exp(q[1]);
  p.inertia = std::exp(q[2]);
  p.friction = q[3];
  return p;
}

// The combinations as functions of q, for the delta method.
Eigen::VectorXd Combinations(const Eigen::Vector4d& q, double g) {
  const double Mt = std::exp(q(0)), p = std::exp(q(1)), J = std::exp(q(2));
  const double L = J / p, c = p / Mt;
  Eigen::VectorXd v(7);
  v << L, c, std::sqrt(g / (L - c)), Mt, p, J, q(3);
  return v;
}

}  // namespace

StateSpace PendulumModel(const PendulumParameters& p) {
  const double det = p.total_mass * p.inertia - p.mass_length * p.mass_length;
  if (!(std::isfinite(det) && det > 0.0 && p.total_mass > 0.0 && p.mass_length > 0.0 &&
        std::isfinite(p.friction) && p.wheel_radius > 0.0 && std::isfinite(p.gravity))) {
    throw std::invalid_argument(
        "PendulumModel: needs M_t, p > 0 and M_t J - p^2 > 0 (finite), got M_t = " +
        std::to_string(p.total_mass) + ", p = " + std::to_string(p.mass_length) +
        ", J = " + std::to_string(p.inertia));
  }
  const double q[kNq] = {std::log(p.total_mass), std::log(p.mass_length),
                         std::log(p.inertia), p.friction};
  Eigen::Matrix<double, kNx, kNx> A;
  Eigen::Matrix<double, kNx, 1> B;
  ContinuousMatrices(q, p.wheel_radius, p.gravity, &A, &B);
  Eigen::MatrixXd C = Eigen::MatrixXd::Zero(kNy, kNx);
  C(0, 0) = 1.0;
  C(1, 1) = 1.0;
  return MakeStateSpace(A, B, C);
}

void GreyBoxSettings::Validate() const {
  PendulumModel(initial);  // throws for an invalid initial guess
  if (max_iterations < 1) {
    throw std::invalid_argument("GreyBoxSettings: max_iterations must be >= 1");
  }
}

const EstimatedQuantity& GreyBoxFit::Quantity(const std::string& name) const {
  for (const EstimatedQuantity& q : quantities) {
    if (q.name == name) return q;
  }
  throw std::out_of_range("GreyBoxFit: no quantity " + name);
}

GreyBoxFit FitGreyBoxModel(const std::vector<IoSegment>& segments, double ts,
                           const GreyBoxSettings& settings) {
  settings.Validate();
  if (!(std::isfinite(ts) && ts > 0.0)) {
    throw std::invalid_argument("FitGreyBoxModel: ts must be > 0");
  }
  if (segments.empty()) throw std::invalid_argument("FitGreyBoxModel: no segments");
  int total = 0;
  for (std::size_t s = 0; s < segments.size(); ++s) {
    const IoSegment& seg = segments[s];
    const std::string where = "FitGreyBoxModel: segment " + std::to_string(s);
    if (seg.u.cols() != 1 || seg.y.cols() != kNy || seg.u.rows() != seg.y.rows()) {
      throw std::invalid_argument(where + ": u is " + SizeString(seg.u) + ", y is " +
                                  SizeString(seg.y) +
                                  "; expected N×1 (τ) and N×2 (x, θ)");
    }
    if (seg.y.rows() < 20) {
      throw std::invalid_argument(where + " has " + std::to_string(seg.y.rows()) +
                                  " samples; at least 20 are needed");
    }
    if (!seg.u.allFinite() || !seg.y.allFinite()) {
      throw std::invalid_argument(where + " holds non-finite data");
    }
    total += static_cast<int>(seg.y.rows());
  }
  const PendulumParameters& known = settings.initial;
  double q[kNq] = {std::log(known.total_mass), std::log(known.mass_length),
                   std::log(known.inertia), known.friction};

  // The innovation gain starts at the steady-state Kalman gain of the initial model
  // (a stable predictor even though the model is unstable).
  const StateSpace d0 = DiscretizeZoh(PendulumModel(known), ts);
  Eigen::Matrix<double, kNx, kNy> K =
      Dlqe(d0.A, Eigen::MatrixXd::Identity(kNx, kNx), d0.C,
           Eigen::MatrixXd::Identity(kNx, kNx) * 1e-6,
           Eigen::Vector2d(1e-8, 1e-6).asDiagonal().toDenseMatrix())
          .L;
  // Element-wise scale of K (its initial magnitudes, floored), K̃ = K ⊘ scale.
  Eigen::Matrix<double, kNx, kNy> kscale =
      K.cwiseAbs().cwiseMax(1e-3 * K.cwiseAbs().maxCoeff()).cwiseMax(1e-12);
  K = K.cwiseQuotient(kscale);
  std::vector<Eigen::Vector4d> x0;
  for (const IoSegment& seg : segments) {
    x0.emplace_back(seg.y(0, 0), seg.y(0, 1), 0.0, 0.0);
  }

  GreyBoxFit fit;
  fit.samples = total;
  Eigen::Vector2d w(1.0, 1.0);
  // Initial weights: the inverse RMS of each output's first difference (noise plus
  // motion within a sample), so that both outputs count.
  {
    Eigen::Vector2d sq = Eigen::Vector2d::Zero();
    int n = 0;
    for (const IoSegment& seg : segments) {
      const Eigen::Index N = seg.y.rows();
      const Eigen::MatrixXd d = seg.y.bottomRows(N - 1) - seg.y.topRows(N - 1);
      sq += d.colwise().squaredNorm().transpose();
      n += static_cast<int>(N - 1);
    }
    for (int o = 0; o < kNy; ++o) w(o) = sq(o) > 0.0 ? 1.0 / std::sqrt(sq(o) / n) : 1.0;
  }
  ceres::Solver::Summary summary;
  std::unique_ptr<ceres::Problem> problem;
  for (int pass = 0; pass < 2; ++pass) {
    problem = std::make_unique<ceres::Problem>();
    for (std::size_t s = 0; s < segments.size(); ++s) {
      auto* cost = new ceres::DynamicAutoDiffCostFunction<GreyBoxPredictionError, 16>(
          new GreyBoxPredictionError(segments[s].u.col(0), segments[s].y, w, kscale, ts,
                                     known.wheel_radius, known.gravity));
      cost->AddParameterBlock(kNq);
      cost->AddParameterBlock(kNx * kNy);
      cost->AddParameterBlock(kNx);
      cost->SetNumResiduals(2 * static_cast<int>(segments[s].y.rows()));
      problem->AddResidualBlock(cost, nullptr, {q, K.data(), x0[s].data()});
    }
    if (!settings.fit_friction) {
      problem->SetManifold(q, new ceres::SubsetManifold(kNq, {3}));
    }
    ceres::Solver::Options options;
    options.linear_solver_type = ceres::DENSE_QR;
    options.max_num_iterations = settings.max_iterations;
    options.function_tolerance = 1e-12;
    options.parameter_tolerance = 1e-12;
    options.gradient_tolerance = 1e-14;
    options.logging_type = ceres::SILENT;
    options.num_threads = 1;
    identification_internal::QuietCeresLog();
    ceres::Solve(options, problem.get(), &summary);
    fit.iterations += summary.num_successful_steps + summary.num_unsuccessful_steps;
    // Re-weight by the residual RMS of each output (unit-variance weighted errors).
    Eigen::Vector2d sq = Eigen::Vector2d::Zero();
    std::vector<double> r;
    problem->Evaluate(ceres::Problem::EvaluateOptions(), nullptr, &r, nullptr, nullptr);
    for (std::size_t i = 0; i < r.size(); ++i) sq(i % 2) += r[i] * r[i];
    const Eigen::Vector2d rms = (sq / (r.size() / 2.0)).cwiseSqrt().cwiseQuotient(w);
    fit.residual_rms = rms;
    if (pass == 0) {
      for (int o = 0; o < kNy; ++o) w(o) = rms(o) > 0.0 ? 1.0 / rms(o) : w(o);
    }
  }
  fit.termination = ceres::TerminationTypeToString(summary.termination_type);
  fit.converged = summary.termination_type == ceres::CONVERGENCE;
  fit.parameters = FromQ(q, known);
  fit.continuous = PendulumModel(fit.parameters);
  fit.discrete = DiscretizeZoh(fit.continuous, ts);
  fit.K = K.cwiseProduct(kscale);
  // The estimated gain need only predict well from the estimated initial states; a
  // predictor for new data must be stable. When A − K C is not, the gain is replaced by
  // the steady-state Kalman gain of the identified model with the residual variances
  // as measurement noise (stable by construction).
  {
    const double radius =
        (fit.discrete.A - fit.K * fit.discrete.C).eigenvalues().cwiseAbs().maxCoeff();
    if (!(radius < 1.0)) {
      fit.K = Dlqe(fit.discrete.A, Eigen::MatrixXd::Identity(kNx, kNx), fit.discrete.C,
                   Eigen::MatrixXd::Identity(kNx, kNx) * 1e-6,
                   fit.residual_rms.cwiseAbs2().asDiagonal().toDenseMatrix())
                  .L;
      fit.kalman_gain_replaced = true;
    }
  }
  for (const Eigen::Vector4d& x : x0) fit.x0.push_back(x);

  // One-step fit per output (as FitLocalModel's fit_percent).
  {
    Eigen::Vector2d err2 = Eigen::Vector2d::Zero(), dev2 = Eigen::Vector2d::Zero(),
                    mean = Eigen::Vector2d::Zero();
    for (const IoSegment& seg : segments) mean += seg.y.colwise().sum().transpose();
    mean /= total;
    for (std::size_t s = 0; s < segments.size(); ++s) {
      const Eigen::MatrixXd yhat =
          PredictOneStep(fit.discrete, fit.K, fit.x0[s], segments[s]);
      err2 += (segments[s].y - yhat).colwise().squaredNorm().transpose();
      dev2 += (segments[s].y.rowwise() - mean.transpose())
                  .colwise()
                  .squaredNorm()
                  .transpose();
    }
    for (int o = 0; o < kNy; ++o) {
      fit.fit_percent(o) =
          dev2(o) > 0.0 ? 100.0 * (1.0 - std::sqrt(err2(o) / dev2(o))) : 0.0;
    }
  }

  // Covariance of q, scaled by the weighted residual variance, to the combinations.
  const Eigen::Vector4d qv(q[0], q[1], q[2], q[3]);
  const Eigen::VectorXd value = Combinations(qv, known.gravity);
  Eigen::VectorXd stddev =
      Eigen::VectorXd::Constant(value.size(), std::numeric_limits<double>::quiet_NaN());
  if (summary.IsSolutionUsable()) {
    // Conditional on the predictor gain and the initial states (nuisance parameters
    // whose sensitivities differ from the physical ones by many decades, which makes
    // the joint JᵀJ numerically singular): held fixed for the covariance.
    for (Eigen::Vector4d& x : x0) problem->SetParameterBlockConstant(x.data());
    problem->SetParameterBlockConstant(K.data());
    ceres::Covariance::Options copt;
    copt.algorithm_type = ceres::DENSE_SVD;
    // DENSE_SVD takes the SVD of J itself, accurate to about 1e-16 relative in its
    // singular values: (σ_min/σ_max)² down to 1e-24 is resolved. Poorly determined
    // directions then show as wide intervals instead of no intervals.
    copt.min_reciprocal_condition_number = 1e-24;
    copt.num_threads = 1;
    ceres::Covariance covariance(copt);
    const std::vector<std::pair<const double*, const double*>> blocks = {{q, q}};
    if (covariance.Compute(blocks, problem.get())) {
      Eigen::Matrix4d cq;
      covariance.GetCovarianceBlock(q, q, cq.data());
      const int residuals = problem->NumResiduals();
      const int parameters = problem->NumParameters() - (settings.fit_friction ? 0 : 1);
      const double sigma2 = residuals > parameters
                                ? 2.0 * summary.final_cost / (residuals - parameters)
                                : 0.0;
      cq *= sigma2;
      Eigen::MatrixXd jac(value.size(), kNq);
      for (int j = 0; j < kNq; ++j) {
        const double h = 1e-6 * std::max(1.0, std::abs(qv(j)));
        Eigen::Vector4d a = qv, b = qv;
        a(j) += h;
        b(j) -= h;
        jac.col(j) =
            (Combinations(a, known.gravity) - Combinations(b, known.gravity)) / (2.0 * h);
      }
      stddev = (jac * cq * jac.transpose()).diagonal().cwiseMax(0.0).cwiseSqrt();
      fit.covariance_available = true;
    }
  }
  const char* names[] = {"equivalent_length", "coupling", "unstable_pole", "total_mass",
                         "mass_length",       "inertia",  "friction"};
  const char* units[] = {"m", "m", "rad/s", "kg", "kg*m", "kg*m^2", "N*s/m"};
  for (int i = 0; i < value.size(); ++i) {
    if (i == 6 && !settings.fit_friction) stddev(i) = 0.0;
    fit.quantities.push_back({names[i], units[i], value(i), stddev(i),
                              value(i) - 1.96 * stddev(i), value(i) + 1.96 * stddev(i)});
  }
  return fit;
}

GreyBoxLpvResult IdentifyGreyBoxLpv(const LogData& log, const GreyBoxSettings& settings,
                                    double tolerance, int min_samples) {
  if (log.u.cols() != 1 || log.y.cols() != 2) {
    throw InputError(log.file, "columns",
                     "the grey-box model needs one input (the wheel torque) and two "
                     "outputs (position, lean angle); the log gives " +
                         std::to_string(log.u.cols()) + " and " +
                         std::to_string(log.y.cols()));
  }
  GreyBoxLpvResult result;
  result.segments = SplitBySchedule(log.rho, tolerance);
  const std::vector<ScheduleGroup> groups =
      GroupBySchedule(&result.segments, tolerance, std::max(min_samples, 20));
  if (groups.empty()) {
    throw InputError(log.file, log.schedule_name,
                     "no segment of constant scheduling value has at least " +
                         std::to_string(std::max(min_samples, 20)) + " samples");
  }
  for (const ScheduleGroup& g : groups) {
    std::vector<IoSegment> data;
    for (int s : g.segments) {
      const ScheduleSegment& seg = result.segments[static_cast<std::size_t>(s)];
      data.push_back({log.u.middleRows(seg.begin, seg.samples()),
                      log.y.middleRows(seg.begin, seg.samples())});
    }
    result.points.push_back(
        {g.rho, FitGreyBoxModel(data, log.ts, settings), static_cast<int>(data.size())});
  }
  return result;
}

LpvFile GreyBoxLpvFile(const GreyBoxLpvResult& result, const LogData& log) {
  LpvFile file;
  file.parameter = "rho";
  file.ts = log.ts;
  file.source =
      "ampc identify --model greybox: linearized virtual pendulum (M_t, m l, J, b_x), "
      "prediction-error fit with an innovation predictor, from " +
      log.file;
  file.states = {"x", "theta", "x_dot", "theta_dot"};
  file.inputs = log.input_names;
  file.outputs = log.output_names;
  for (const GreyBoxPoint& p : result.points) {
    LpvFilePoint q;
    q.rho = p.rho;
    q.continuous = p.fit.continuous;
    q.discrete = p.fit.discrete;
    q.x_op = Eigen::VectorXd::Zero(4);
    q.u_op = Eigen::VectorXd::Zero(1);
    q.innovation_gain = p.fit.K;
    q.fit["samples"] = p.fit.samples;
    q.fit["segments"] = p.segments;
    for (const EstimatedQuantity& e : p.fit.quantities) {
      if (!std::isfinite(e.value)) continue;  // e.g. no real unstable pole
      q.fit[e.name] = e.value;
      if (std::isfinite(e.std)) q.fit[e.name + ".std"] = e.std;
    }
    for (int o = 0; o < 2; ++o) {
      const std::string& name = log.output_names.at(static_cast<std::size_t>(o));
      q.fit[name + ".fit_percent"] = p.fit.fit_percent(o);
      q.fit[name + ".residual_rms"] = p.fit.residual_rms(o);
    }
    if (!p.fit.converged) q.note = "the fit stopped: " + p.fit.termination;
    if (p.fit.kalman_gain_replaced) {
      q.note += std::string(q.note.empty() ? "" : "; ") +
                "innovation_gain: the Kalman gain of the identified model (the "
                "estimated one gave an unstable predictor)";
    }
    file.points.push_back(std::move(q));
  }
  return file;
}

}  // namespace ampc
