#include "ampc/identification/fit_local_model.h"

#include <algorithm>
#include <cmath>
#include <memory>
#include <stdexcept>

#include <ceres/ceres.h>
#include <unsupported/Eigen/MatrixFunctions>

#include "ampc/core/systems/discretize.h"
#include "ceres_log_internal.h"

namespace ampc {
namespace {

// Prediction errors of one output's observer-canonical predictor over one segment, in
// scaled units. Parameter blocks: a (n), b (n·nu), x0 (n) and, for kInnovation, k (n).
class PredictionError {
 public:
  PredictionError(Eigen::MatrixXd u, Eigen::VectorXd y, int n, PredictorForm form)
      : u_(std::move(u)), y_(std::move(y)), n_(n), form_(form) {}

  template <typename T>
  bool operator()(T const* const* p, T* residuals) const {
    using std::isfinite;
    const T* a = p[0];
    const T* b = p[1];
    const T* x0 = p[2];
    const T* k = form_ == PredictorForm::kInnovation ? p[3] : nullptr;
    const int nu = static_cast<int>(u_.cols());
    std::vector<T> x(x0, x0 + n_), next(n_);
    for (int t = 0; t < y_.size(); ++t) {
      const T e = T(y_(t)) - x[0];
      if (!isfinite(e)) return false;  // the predictor diverged: reject the step
      residuals[t] = e;
      for (int i = 0; i < n_; ++i) {
        T xi = -a[i] * x[0];
        if (i + 1 < n_) xi += x[i + 1];
        for (int j = 0; j < nu; ++j) xi += b[i * nu + j] * u_(t, j);
        switch (form_) {
          case PredictorForm::kInnovation:
            xi += k[i] * e;
            break;
          case PredictorForm::kArx:
            xi -= a[i] * e;
            break;
          case PredictorForm::kOutputError:
            break;
        }
        next[i] = xi;
      }
      std::swap(x, next);
    }
    return true;
  }

 private:
  Eigen::MatrixXd u_;  // N × nu, row-major access by (t, j)
  Eigen::VectorXd y_;
  int n_;
  PredictorForm form_;
};

double ScaleOf(double rms) { return rms > 0.0 && std::isfinite(rms) ? rms : 1.0; }

// True when the Jacobian at the solution has full column rank: σ_min/σ_max ≥ 1e-7,
// the test ceres::Covariance applies to JᵀJ (reciprocal condition ≥ 1e-14). Checked
// first so that a rank-deficient problem (e.g. K unidentifiable on noise-free data) is
// reported as data, not logged as an error by Ceres.
bool FullRank(ceres::Problem* problem) {
  ceres::CRSMatrix crs;
  if (!problem->Evaluate(ceres::Problem::EvaluateOptions(), nullptr, nullptr, nullptr,
                         &crs)) {
    return false;
  }
  Eigen::MatrixXd J = Eigen::MatrixXd::Zero(crs.num_rows, crs.num_cols);
  for (int r = 0; r < crs.num_rows; ++r) {
    for (int i = crs.rows[r]; i < crs.rows[r + 1]; ++i) J(r, crs.cols[i]) = crs.values[i];
  }
  const Eigen::VectorXd sv = Eigen::JacobiSVD<Eigen::MatrixXd>(J).singularValues();
  return sv.size() > 0 && sv(0) > 0.0 && sv(sv.size() - 1) >= 1e-7 * sv(0);
}

// Fits one output's MISO model; u and y are in scaled units (divided by su, sy).
OutputFit FitOneOutput(const std::vector<Eigen::MatrixXd>& us,
                       const std::vector<Eigen::VectorXd>& ys, const FitSettings& s) {
  const int n = s.order;
  const int nu = static_cast<int>(us.front().cols());
  const int ntheta = n * (1 + nu);
  // ARX least squares: y_k = -Σ a_i y_{k-i} + Σ b_i^T u_{k-i}.
  int rows = 0;
  for (const Eigen::VectorXd& y : ys) rows += static_cast<int>(y.size()) - n;
  Eigen::MatrixXd phi(rows, ntheta);
  Eigen::VectorXd target(rows);
  int r = 0;
  for (std::size_t seg = 0; seg < ys.size(); ++seg) {
    for (int t = n; t < ys[seg].size(); ++t, ++r) {
      for (int i = 0; i < n; ++i) {
        phi(r, i) = -ys[seg](t - 1 - i);
        for (int j = 0; j < nu; ++j) phi(r, n + i * nu + j) = us[seg](t - 1 - i, j);
      }
      target(r) = ys[seg](t);
    }
  }
  const Eigen::VectorXd theta = phi.completeOrthogonalDecomposition().solve(target);

  std::vector<double> a(theta.data(), theta.data() + n);
  std::vector<double> b(theta.data() + n, theta.data() + ntheta);
  std::vector<double> k(n);
  for (int i = 0; i < n; ++i) k[i] = -a[i];  // the ARX predictor
  std::vector<std::vector<double>> x0(ys.size(), std::vector<double>(n, 0.0));

  ceres::Problem problem;
  for (std::size_t seg = 0; seg < ys.size(); ++seg) {
    auto* cost = new ceres::DynamicAutoDiffCostFunction<PredictionError, 4>(
        new PredictionError(us[seg], ys[seg], n, s.form));
    cost->AddParameterBlock(n);
    cost->AddParameterBlock(n * nu);
    cost->AddParameterBlock(n);
    std::vector<double*> blocks = {a.data(), b.data(), x0[seg].data()};
    if (s.form == PredictorForm::kInnovation) {
      cost->AddParameterBlock(n);
      blocks.push_back(k.data());
    }
    cost->SetNumResiduals(static_cast<int>(ys[seg].size()));
    problem.AddResidualBlock(cost, nullptr, blocks);
  }

  ceres::Solver::Options options;
  options.linear_solver_type = ceres::DENSE_QR;
  options.max_num_iterations = s.max_iterations;
  options.function_tolerance = s.function_tolerance;
  options.parameter_tolerance = s.parameter_tolerance;
  options.gradient_tolerance = 1e-14;
  options.logging_type = ceres::SILENT;
  options.minimizer_progress_to_stdout = false;
  options.num_threads = 1;
  ceres::Solver::Summary summary;
  identification_internal::QuietCeresLog();
  ceres::Solve(options, &problem, &summary);

  OutputFit fit;
  fit.a = Eigen::Map<const Eigen::VectorXd>(a.data(), n);
  fit.b = Eigen::Map<
      const Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>>(
      b.data(), n, nu);
  switch (s.form) {
    case PredictorForm::kInnovation:
      fit.k = Eigen::Map<const Eigen::VectorXd>(k.data(), n);
      break;
    case PredictorForm::kArx:
      fit.k = -fit.a;
      break;
    case PredictorForm::kOutputError:
      fit.k = Eigen::VectorXd::Zero(n);
      break;
  }
  for (const auto& x : x0)
    fit.x0.push_back(Eigen::Map<const Eigen::VectorXd>(x.data(), n));
  fit.initial_cost = summary.initial_cost;
  fit.final_cost = summary.final_cost;
  fit.iterations = summary.num_successful_steps + summary.num_unsuccessful_steps;
  fit.termination = ceres::TerminationTypeToString(summary.termination_type);
  fit.converged = summary.termination_type == ceres::CONVERGENCE;

  if (s.compute_covariance && summary.IsSolutionUsable() && FullRank(&problem)) {
    ceres::Covariance::Options copt;
    copt.algorithm_type = ceres::DENSE_SVD;
    copt.num_threads = 1;
    ceres::Covariance covariance(copt);
    std::vector<const double*> wanted = {a.data(), b.data()};
    if (s.form == PredictorForm::kInnovation) wanted.push_back(k.data());
    std::vector<std::pair<const double*, const double*>> pairs;
    for (const double* w : wanted) pairs.emplace_back(w, w);
    if (covariance.Compute(pairs, &problem)) {
      int total = 0;
      for (const Eigen::VectorXd& y : ys) total += static_cast<int>(y.size());
      const int p = problem.NumParameters();
      const double sigma2 = total > p ? 2.0 * summary.final_cost / (total - p) : 0.0;
      auto stddev = [&](const double* block, int size) {
        Eigen::MatrixXd c(size, size);
        covariance.GetCovarianceBlock(block, block, c.data());
        return Eigen::VectorXd((sigma2 * c.diagonal().array()).max(0.0).sqrt());
      };
      fit.a_std = stddev(a.data(), n);
      const Eigen::VectorXd bs = stddev(b.data(), n * nu);
      fit.b_std = Eigen::Map<
          const Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>>(
          bs.data(), n, nu);
      if (s.form == PredictorForm::kInnovation) fit.k_std = stddev(k.data(), n);
      fit.covariance_available = true;
    }
  }
  return fit;
}

Eigen::MatrixXd Stack(const std::vector<Eigen::MatrixXd>& blocks, bool diagonal) {
  int rows = 0, cols = 0;
  for (const Eigen::MatrixXd& m : blocks) {
    rows += static_cast<int>(m.rows());
    cols = diagonal ? cols + static_cast<int>(m.cols())
                    : std::max(cols, static_cast<int>(m.cols()));
  }
  Eigen::MatrixXd out = Eigen::MatrixXd::Zero(rows, cols);
  int r = 0, c = 0;
  for (const Eigen::MatrixXd& m : blocks) {
    out.block(r, c, m.rows(), m.cols()) = m;
    r += static_cast<int>(m.rows());
    if (diagonal) c += static_cast<int>(m.cols());
  }
  return out;
}

}  // namespace

const char* to_string(PredictorForm form) {
  switch (form) {
    case PredictorForm::kInnovation:
      return "innovation";
    case PredictorForm::kArx:
      return "arx";
    case PredictorForm::kOutputError:
      return "output_error";
  }
  return "unknown";
}

void FitSettings::Validate() const {
  if (order < 1 || order > 20) {
    throw std::invalid_argument("FitSettings: order must be in [1, 20], got " +
                                std::to_string(order));
  }
  if (max_iterations < 1) {
    throw std::invalid_argument("FitSettings: max_iterations must be >= 1, got " +
                                std::to_string(max_iterations));
  }
  if (!(function_tolerance > 0.0)) {
    throw std::invalid_argument("FitSettings: function_tolerance must be > 0");
  }
  if (!(parameter_tolerance > 0.0)) {
    throw std::invalid_argument("FitSettings: parameter_tolerance must be > 0");
  }
}

StateSpace ObserverCanonicalModel(const Eigen::VectorXd& a, const Eigen::MatrixXd& b,
                                  double ts) {
  const int n = static_cast<int>(a.size());
  if (n < 1 || b.rows() != n) {
    throw std::invalid_argument("ObserverCanonicalModel: a has size " +
                                std::to_string(n) + ", b is " + SizeString(b) +
                                "; expected n ≥ 1 and b with n rows");
  }
  Eigen::MatrixXd A = Eigen::MatrixXd::Zero(n, n);
  A.col(0) = -a;
  for (int i = 0; i + 1 < n; ++i) A(i, i + 1) = 1.0;
  Eigen::MatrixXd C = Eigen::MatrixXd::Zero(1, n);
  C(0, 0) = 1.0;
  return MakeStateSpace(A, b, C, {}, ts);
}

LocalModelFit FitLocalModel(const std::vector<IoSegment>& segments, double ts,
                            const FitSettings& settings) {
  settings.Validate();
  if (!(ts > 0.0) || !std::isfinite(ts)) {
    throw std::invalid_argument("FitLocalModel: ts must be > 0");
  }
  if (segments.empty()) throw std::invalid_argument("FitLocalModel: no segments");
  const int n = settings.order;
  const int nu = static_cast<int>(segments.front().u.cols());
  const int ny = static_cast<int>(segments.front().y.cols());
  if (nu < 1 || ny < 1) {
    throw std::invalid_argument("FitLocalModel: need at least one input and one output");
  }
  int total = 0;
  for (std::size_t s = 0; s < segments.size(); ++s) {
    const IoSegment& seg = segments[s];
    const std::string where = "FitLocalModel: segment " + std::to_string(s);
    if (seg.u.cols() != nu || seg.y.cols() != ny || seg.u.rows() != seg.y.rows()) {
      throw std::invalid_argument(where + ": u is " + SizeString(seg.u) + ", y is " +
                                  SizeString(seg.y) + "; expected N×" +
                                  std::to_string(nu) + " and N×" + std::to_string(ny));
    }
    if (seg.y.rows() < 2 * n + 1) {
      throw std::invalid_argument(where + " has " + std::to_string(seg.y.rows()) +
                                  " samples; order " + std::to_string(n) +
                                  " needs at least " + std::to_string(2 * n + 1));
    }
    if (!seg.u.allFinite() || !seg.y.allFinite()) {
      throw std::invalid_argument(where + " holds non-finite data");
    }
    total += static_cast<int>(seg.y.rows());
  }
  const int per_output = n * (1 + nu) + n * static_cast<int>(segments.size()) +
                         (settings.form == PredictorForm::kInnovation ? n : 0);
  if (total <= per_output) {
    throw std::invalid_argument("FitLocalModel: " + std::to_string(total) +
                                " samples for " + std::to_string(per_output) +
                                " parameters per output");
  }

  // Scale inputs and outputs to unit RMS for a well-conditioned problem.
  Eigen::RowVectorXd su(nu), sy(ny);
  for (int j = 0; j < nu; ++j) {
    double sq = 0.0;
    for (const IoSegment& seg : segments) sq += seg.u.col(j).squaredNorm();
    su(j) = ScaleOf(std::sqrt(sq / total));
  }
  for (int o = 0; o < ny; ++o) {
    double sq = 0.0;
    for (const IoSegment& seg : segments) sq += seg.y.col(o).squaredNorm();
    sy(o) = ScaleOf(std::sqrt(sq / total));
  }
  std::vector<Eigen::MatrixXd> us;
  for (const IoSegment& seg : segments)
    us.push_back(seg.u.array().rowwise() / su.array());

  LocalModelFit result;
  result.samples = total;
  result.parameters = per_output * ny;
  std::vector<Eigen::MatrixXd> As, Bs, Cs, Ks;
  for (int o = 0; o < ny; ++o) {
    std::vector<Eigen::VectorXd> ys;
    for (const IoSegment& seg : segments) ys.push_back(seg.y.col(o) / sy(o));
    OutputFit fit = FitOneOutput(us, ys, settings);
    // Back to physical units: b_ij = bs_ij sy / su_j; x0 = x0s sy; a and k unchanged.
    for (int j = 0; j < nu; ++j) {
      fit.b.col(j) *= sy(o) / su(j);
      if (fit.covariance_available) fit.b_std.col(j) *= sy(o) / su(j);
    }
    for (Eigen::VectorXd& x : fit.x0) x *= sy(o);
    fit.initial_cost *= sy(o) * sy(o);
    fit.final_cost *= sy(o) * sy(o);

    const StateSpace m = ObserverCanonicalModel(fit.a, fit.b, ts);
    double err2 = 0.0, dev2 = 0.0, mean = 0.0;
    for (const IoSegment& seg : segments) mean += seg.y.col(o).sum();
    mean /= total;
    for (std::size_t s = 0; s < segments.size(); ++s) {
      IoSegment one{segments[s].u, segments[s].y.col(o)};
      const Eigen::MatrixXd yhat = PredictOneStep(m, fit.k, fit.x0[s], one);
      err2 += (one.y - yhat).squaredNorm();
      dev2 += (one.y.array() - mean).matrix().squaredNorm();
    }
    fit.residual_rms = std::sqrt(err2 / total);
    fit.fit_percent =
        dev2 > 0.0 ? 100.0 * (1.0 - std::sqrt(err2 / dev2)) : (err2 == 0.0 ? 100.0 : 0.0);
    As.push_back(m.A);
    Bs.push_back(m.B);
    Cs.push_back(m.C);
    Ks.push_back(fit.k);
    result.outputs.push_back(std::move(fit));
  }
  result.model =
      MakeStateSpace(Stack(As, true), Stack(Bs, false), Stack(Cs, true), {}, ts);
  result.K = Stack(Ks, true);
  return result;
}

Eigen::MatrixXd PredictOneStep(const StateSpace& sys, const Eigen::MatrixXd& K,
                               const Eigen::VectorXd& x0, const IoSegment& data) {
  sys.Validate();
  if (K.rows() != sys.nx() || K.cols() != sys.ny() || x0.size() != sys.nx() ||
      data.u.cols() != sys.nu() || data.y.cols() != sys.ny() ||
      data.u.rows() != data.y.rows()) {
    throw std::invalid_argument(
        "PredictOneStep: K is " + SizeString(K) + ", x0 has " +
        std::to_string(x0.size()) + ", u is " + SizeString(data.u) + ", y is " +
        SizeString(data.y) + "; model has nx=" + std::to_string(sys.nx()) +
        ", nu=" + std::to_string(sys.nu()) + ", ny=" + std::to_string(sys.ny()));
  }
  Eigen::MatrixXd yhat(data.y.rows(), sys.ny());
  Eigen::VectorXd x = x0;
  for (int t = 0; t < data.y.rows(); ++t) {
    const Eigen::VectorXd u = data.u.row(t).transpose();
    const Eigen::VectorXd yp = sys.C * x + sys.D * u;
    yhat.row(t) = yp.transpose();
    x = sys.A * x + sys.B * u + K * (data.y.row(t).transpose() - yp);
  }
  return yhat;
}

Eigen::MatrixXd MarkovParameters(const StateSpace& sys, int count) {
  sys.Validate();
  if (count < 1) throw std::invalid_argument("MarkovParameters: count must be >= 1");
  Eigen::MatrixXd out(count * sys.ny(), sys.nu());
  Eigen::MatrixXd AkB = sys.B;
  for (int i = 0; i < count; ++i) {
    out.middleRows(i * sys.ny(), sys.ny()) = sys.C * AkB;
    AkB = sys.A * AkB;
  }
  return out;
}

ContinuousConversion UndiscretizeZoh(const StateSpace& sys) {
  sys.Validate();
  if (!sys.IsDiscrete()) {
    throw std::invalid_argument("UndiscretizeZoh: the model is continuous (ts = 0)");
  }
  ContinuousConversion out;
  const int nx = sys.nx(), nu = sys.nu();
  const Eigen::EigenSolver<Eigen::MatrixXd> eig(sys.A);
  const double scale = std::max(1.0, sys.A.norm());
  for (int i = 0; i < nx; ++i) {
    const std::complex<double> l = eig.eigenvalues()(i);
    if (std::abs(l) <= 1e-12 * scale) {
      out.reason = "A has an eigenvalue at 0 (a pure delay has no continuous model)";
      return out;
    }
    if (l.real() < 0.0 && std::abs(l.imag()) <= 1e-9 * std::abs(l)) {
      out.reason = "A has the negative real eigenvalue " + std::to_string(l.real()) +
                   " (no real matrix logarithm)";
      return out;
    }
  }
  Eigen::MatrixXd M = Eigen::MatrixXd::Zero(nx + nu, nx + nu);
  M.topLeftCorner(nx, nx) = sys.A;
  M.topRightCorner(nx, nu) = sys.B;
  M.bottomRightCorner(nu, nu).setIdentity();
  const Eigen::MatrixXd L = M.log() / sys.ts;
  if (!L.allFinite()) {
    out.reason = "the matrix logarithm is not finite";
    return out;
  }
  StateSpace c =
      MakeStateSpace(L.topLeftCorner(nx, nx), L.topRightCorner(nx, nu), sys.C, sys.D);
  const StateSpace back = DiscretizeZoh(c, sys.ts);
  const double err = std::max((back.A - sys.A).norm(), (back.B - sys.B).norm());
  if (!(err <= 1e-8 * std::max(1.0, M.norm()))) {
    out.reason = "the matrix logarithm did not verify (re-discretization error " +
                 std::to_string(err) + ")";
    return out;
  }
  out.ok = true;
  out.model = std::move(c);
  return out;
}

}  // namespace ampc
