// Ruiz equilibration with cost scaling (ruiz_scaling_internal.h).

#include "ampc/solvers/linalg/ruiz_scaling_internal.h"

#include <algorithm>
#include <cmath>

namespace ampc::internal {

namespace {

constexpr double kMinScaling = 1e-4;  // Norms below this are left alone.
constexpr double kMaxScaling = 1e4;   // Norms clamped to this.

double LimitScaling(double v) {
  if (v < kMinScaling) return 1.0;
  return std::min(v, kMaxScaling);
}

// The largest f(k) ≥ 0 over k in [b, e), f called in order (it may write): four running
// maxima, chains the core overlaps where one would wait on each max's latency. max is
// exact, so the value is one running maximum's.
template <class F>
double MaxOver(int b, int e, F f) {
  double m0 = 0.0, m1 = 0.0, m2 = 0.0, m3 = 0.0;
  int k = b;
  for (; k + 4 <= e; k += 4) {
    m0 = std::max(m0, f(k));
    m1 = std::max(m1, f(k + 1));
    m2 = std::max(m2, f(k + 2));
    m3 = std::max(m3, f(k + 3));
  }
  for (; k < e; ++k) m0 = std::max(m0, f(k));
  return std::max(std::max(m0, m1), std::max(m2, m3));
}

}  // namespace

// Each pass is one sweep over P's and A's values that scales them and takes the norms
// the next pass needs. γ_t is known only at the pass's end: it is applied to P's values
// as the next pass (or the end) scales them, and to P's column norms as a factor, since
// max_k fl(γ|v_k|) = fl(γ max_k |v_k|) (rounding is monotone). Each value sees the same
// products in the same order as when scaling and measuring run in separate sweeps
// (p · d_i d_j · γ_1 · d'_i d'_j · γ_2 …), so the bytes are those of that plainer form.
void RuizScaling::Equilibrate(SparseMatrixd* Pp, SparseMatrixd* Ap,
                              const Eigen::VectorXd& q, int iterations) {
  SparseMatrixd& P = *Pp;
  SparseMatrixd& A = *Ap;
  const int n = static_cast<int>(P.cols());
  const int m = static_cast<int>(A.rows());
  D_.setOnes(n);
  E_.setOnes(m);
  c_ = 1.0;
  dn_.resize(n);
  em_.resize(m);
  // Per column j: the largest |P| and |A| (P's before its γ), per row: the largest |A|.
  p_max_.setZero(n);
  a_max_.setZero(n);
  row_max_.setZero(m);
  // The sweeps' lambdas take plain pointers by value (fewer instructions than
  // references to the vectors).
  double* const pv = P.valuePtr();
  double* const av = A.valuePtr();
  const int* const p_outer = P.outerIndexPtr();
  const int* const p_inner = P.innerIndexPtr();
  const int* const a_outer = A.outerIndexPtr();
  const int* const a_inner = A.innerIndexPtr();
  double* const rmax = row_max_.data();
  const double* const dnv = dn_.data();
  const double* const emv = em_.data();
  // |A|'s entry k, its row's maximum updated.
  const auto a_abs = [av, a_inner, rmax](int k) {
    const double v = std::abs(av[k]);
    double& r = rmax[a_inner[k]];
    r = std::max(r, v);
    return v;
  };
  for (int j = 0; j < n; ++j) {
    p_max_[j] =
        MaxOver(p_outer[j], p_outer[j + 1], [pv](int k) { return std::abs(pv[k]); });
    a_max_[j] = MaxOver(a_outer[j], a_outer[j + 1], a_abs);
  }
  qs_ = q;
  // The previous pass's γ, not yet applied to P's values (1 before the first: ×1 is
  // exact).
  double gamma = 1.0;
  for (int it = 0; it < iterations; ++it) {
    for (int j = 0; j < n; ++j) {
      dn_[j] = 1.0 / std::sqrt(LimitScaling(std::max(gamma * p_max_[j], a_max_[j])));
    }
    for (int i = 0; i < m; ++i) em_[i] = 1.0 / std::sqrt(LimitScaling(row_max_[i]));
    row_max_.setZero();
    double mean = 0.0;
    for (int j = 0; j < n; ++j) {
      const double dj = dnv[j];
      p_max_[j] =
          MaxOver(p_outer[j], p_outer[j + 1], [pv, p_inner, dnv, gamma, dj](int k) {
            double v = pv[k] * gamma;
            v *= dnv[p_inner[k]] * dj;
            pv[k] = v;
            return std::abs(v);
          });
      mean += p_max_[j];
      a_max_[j] =
          MaxOver(a_outer[j], a_outer[j + 1], [av, a_inner, emv, dj, &a_abs](int k) {
            av[k] *= emv[a_inner[k]] * dj;
            return a_abs(k);
          });
    }
    qs_.array() *= dn_.array();
    D_.array() *= dn_.array();
    E_.array() *= em_.array();
    mean = n > 0 ? mean / n : 0.0;
    const double qn = n > 0 ? qs_.lpNorm<Eigen::Infinity>() : 0.0;
    gamma = 1.0 / LimitScaling(std::max(mean, qn));
    qs_ *= gamma;
    c_ *= gamma;
  }
  if (iterations > 0) {
    const int nnz = static_cast<int>(P.nonZeros());
    for (int k = 0; k < nnz; ++k) pv[k] *= gamma;
  }
}

}  // namespace ampc::internal
