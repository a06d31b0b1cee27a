#include "ampc/core/design/riccati.h"

#include <cmath>
#include <complex>
#include <limits>
#include <stdexcept>
#include <string>

#include <Eigen/Eigenvalues>

#include "ampc/common/interrupt.h"
#include "ampc/core/systems/analysis_internal.h"
#include "ampc/core/systems/state_space.h"

namespace ampc {

namespace {

constexpr int kMaxDoublingIterations = 100;
constexpr int kMaxNewtonSteps = 6;
constexpr double kAcceptResidual = 1e-8;

using internal::Dims;

// The equation after removing the cross term: Ā = A − B R⁻¹ Nᵀ, Q̄ = Q − N R⁻¹ Nᵀ,
// G = B R⁻¹ Bᵀ.
struct Reduced {
  Eigen::MatrixXd A;
  Eigen::MatrixXd G;
  Eigen::MatrixXd Q;
};

void CheckSymmetric(const Eigen::MatrixXd& m, const char* name, const char* who) {
  const double scale = m.norm();
  if ((m - m.transpose()).norm() > 1e-10 * scale) {
    throw std::invalid_argument(std::string(who) + ": " + name + " must be symmetric");
  }
}

// Validates sizes, finiteness, symmetry and R > 0; returns N filled with zeros if empty.
Eigen::MatrixXd CheckInputs(const Eigen::MatrixXd& A, const Eigen::MatrixXd& B,
                            const Eigen::MatrixXd& Q, const Eigen::MatrixXd& R,
                            const Eigen::MatrixXd& N, const char* who) {
  const Eigen::Index n = A.rows();
  const std::string w(who);
  if (n == 0 || A.cols() != n) {
    throw std::invalid_argument(w + ": A must be square and non-empty, got " +
                                SizeString(A));
  }
  const Eigen::Index m = B.cols();
  if (B.rows() != n || m == 0) {
    throw std::invalid_argument(w + ": B is " + SizeString(B) + ", expected " +
                                std::to_string(n) + "×m with m ≥ 1");
  }
  if (Q.rows() != n || Q.cols() != n) {
    throw std::invalid_argument(w + ": Q is " + SizeString(Q) + ", expected " +
                                Dims(n, n));
  }
  if (R.rows() != m || R.cols() != m) {
    throw std::invalid_argument(w + ": R is " + SizeString(R) + ", expected " +
                                Dims(m, m));
  }
  if (N.size() != 0 && (N.rows() != n || N.cols() != m)) {
    throw std::invalid_argument(w + ": N is " + SizeString(N) + ", expected " +
                                Dims(n, m) + " or empty");
  }
  for (const auto& [mat, name] :
       {std::pair{&A, "A"}, std::pair{&B, "B"}, std::pair{&Q, "Q"}, std::pair{&R, "R"},
        std::pair{&N, "N"}}) {
    if (!mat->allFinite()) {
      throw std::invalid_argument(w + ": " + name + " has non-finite entries");
    }
  }
  CheckSymmetric(Q, "Q", who);
  CheckSymmetric(R, "R", who);
  Eigen::LLT<Eigen::MatrixXd> llt(0.5 * (R + R.transpose()));
  if (llt.info() != Eigen::Success) {
    throw std::invalid_argument(w + ": R must be positive definite");
  }
  return N.size() == 0 ? Eigen::MatrixXd::Zero(n, m) : N;
}

Reduced Reduce(const Eigen::MatrixXd& A, const Eigen::MatrixXd& B,
               const Eigen::MatrixXd& Q, const Eigen::MatrixXd& R,
               const Eigen::MatrixXd& N) {
  Eigen::LLT<Eigen::MatrixXd> llt(0.5 * (R + R.transpose()));
  Reduced r;
  const Eigen::MatrixXd rinv_nt = llt.solve(N.transpose());  // R⁻¹ Nᵀ
  r.A = A - B * rinv_nt;
  r.Q = Q - N * rinv_nt;
  r.Q = 0.5 * (r.Q + r.Q.transpose());
  r.G = B * llt.solve(B.transpose());
  r.G = 0.5 * (r.G + r.G.transpose());
  return r;
}

void CheckStructure(const Eigen::MatrixXd& A, const Eigen::MatrixXd& B,
                    const Reduced& red, bool discrete, const char* who) {
  if (!internal::PbhModesControllable(A, B, 1e-9, 1, discrete)) {
    throw std::invalid_argument(std::string(who) + ": (A, B) is not stabilizable");
  }
  if (!internal::PbhModesControllable(red.A.transpose(), red.Q, 1e-9, 2, discrete)) {
    throw std::invalid_argument(
        std::string(who) +
        ": (A − B R⁻¹ Nᵀ, Q − N R⁻¹ Nᵀ) has an unobservable mode on the " +
        (discrete ? "unit circle" : "imaginary axis"));
  }
}

// Solves Tᴴ Y T − Y = F (stein) or Tᴴ Y + Y T = F (Lyapunov) for upper-triangular T,
// column by column.
Eigen::MatrixXcd SolveTriangular(const Eigen::MatrixXcd& T, const Eigen::MatrixXcd& F,
                                 bool stein) {
  const Eigen::Index n = T.rows();
  const Eigen::MatrixXcd th = T.adjoint();
  Eigen::MatrixXcd Y = Eigen::MatrixXcd::Zero(n, n);
  Eigen::MatrixXcd lhs(n, n);
  for (Eigen::Index j = 0; j < n; ++j) {
    // r = Σ_{l<j} Y_l T_lj.
    Eigen::VectorXcd r = Y.leftCols(j) * T.col(j).head(j);
    Eigen::VectorXcd rhs;
    if (stein) {
      lhs = T(j, j) * th;
      lhs.diagonal().array() -= 1.0;
      rhs = F.col(j) - th * r;
    } else {
      lhs = th;
      lhs.diagonal().array() += T(j, j);
      rhs = F.col(j) - r;
    }
    Y.col(j) = lhs.triangularView<Eigen::Lower>().solve(rhs);
  }
  return Y;
}

// Solves Akᵀ D Ak − D = F (discrete) or Akᵀ D + D Ak = F (continuous) for symmetric D.
Eigen::MatrixXd SolveLinearMatrixEquation(const Eigen::MatrixXd& ak,
                                          const Eigen::MatrixXd& F, bool discrete) {
  Eigen::ComplexSchur<Eigen::MatrixXd> schur(ak);
  const Eigen::MatrixXcd& U = schur.matrixU();
  const Eigen::MatrixXcd ft = U.adjoint() * F.cast<std::complex<double>>() * U;
  const Eigen::MatrixXcd Y = SolveTriangular(schur.matrixT(), ft, discrete);
  Eigen::MatrixXd d = (U * Y * U.adjoint()).real();
  return 0.5 * (d + d.transpose());
}

struct Evaluation {
  Eigen::MatrixXd residual;
  Eigen::MatrixXd closed_loop;  // A − B K
  double relative = 0.0;
};

double Relative(double res, double scale) {
  return scale > 0.0 ? res / scale
                     : (res > 0.0 ? std::numeric_limits<double>::infinity() : 0.0);
}

Evaluation EvaluateDare(const Eigen::MatrixXd& A, const Eigen::MatrixXd& B,
                        const Eigen::MatrixXd& Q, const Eigen::MatrixXd& R,
                        const Eigen::MatrixXd& N, const Eigen::MatrixXd& X) {
  const Eigen::MatrixXd xa = X * A;
  const Eigen::MatrixXd xb = X * B;
  const Eigen::MatrixXd atxa = A.transpose() * xa;
  const Eigen::MatrixXd s = R + B.transpose() * xb;
  const Eigen::MatrixXd gt = B.transpose() * xa + N.transpose();  // BᵀXA + Nᵀ
  Eigen::LDLT<Eigen::MatrixXd> ldlt(0.5 * (s + s.transpose()));
  const Eigen::MatrixXd K = ldlt.solve(gt);
  const Eigen::MatrixXd coupling = gt.transpose() * K;
  Evaluation e;
  e.residual = atxa - coupling + Q - X;
  e.residual = 0.5 * (e.residual + e.residual.transpose());
  e.closed_loop = A - B * K;
  e.relative =
      Relative(e.residual.norm(), X.norm() + atxa.norm() + coupling.norm() + Q.norm());
  if (!e.residual.allFinite()) e.relative = std::numeric_limits<double>::infinity();
  return e;
}

Evaluation EvaluateCare(const Eigen::MatrixXd& A, const Eigen::MatrixXd& B,
                        const Eigen::MatrixXd& Q, const Eigen::MatrixXd& R,
                        const Eigen::MatrixXd& N, const Eigen::MatrixXd& X) {
  Eigen::LLT<Eigen::MatrixXd> llt(0.5 * (R + R.transpose()));
  const Eigen::MatrixXd atx = A.transpose() * X;
  const Eigen::MatrixXd gt = B.transpose() * X + N.transpose();  // BᵀX + Nᵀ
  const Eigen::MatrixXd K = llt.solve(gt);
  const Eigen::MatrixXd coupling = gt.transpose() * K;
  Evaluation e;
  e.residual = atx + atx.transpose() - coupling + Q;
  e.residual = 0.5 * (e.residual + e.residual.transpose());
  e.closed_loop = A - B * K;
  e.relative = Relative(e.residual.norm(), 2.0 * atx.norm() + coupling.norm() + Q.norm());
  if (!e.residual.allFinite()) e.relative = std::numeric_limits<double>::infinity();
  return e;
}

// Structure-preserving doubling on (A0, G0, H0); returns lim H_k.
Eigen::MatrixXd Doubling(Eigen::MatrixXd a, Eigen::MatrixXd g, Eigen::MatrixXd h,
                         int* iterations) {
  const Eigen::Index n = a.rows();
  const Eigen::MatrixXd eye = Eigen::MatrixXd::Identity(n, n);
  for (int k = 0; k < kMaxDoublingIterations; ++k) {
    ThrowIfInterrupted();  // O(n³) an iteration: a large model stops promptly
    Eigen::PartialPivLU<Eigen::MatrixXd> lu(eye + g * h);
    const Eigen::MatrixXd w_a = lu.solve(a);  // (I + G H)⁻¹ A
    const Eigen::MatrixXd w_g = lu.solve(g);  // (I + G H)⁻¹ G
    Eigen::MatrixXd h_next = h + a.transpose() * h * w_a;
    Eigen::MatrixXd g_next = g + a * w_g * a.transpose();
    a = a * w_a;
    h_next = 0.5 * (h_next + h_next.transpose());
    g = 0.5 * (g_next + g_next.transpose());
    const double change = (h_next - h).norm();
    h = std::move(h_next);
    *iterations = k + 1;
    if (!h.allFinite()) break;
    if (change <= 1e-14 * h.norm() || a.norm() == 0.0) break;
  }
  return h;
}

double StabilityMargin(const Eigen::MatrixXd& closed_loop, bool discrete) {
  const Eigen::VectorXcd eig = closed_loop.eigenvalues();
  double worst = -std::numeric_limits<double>::infinity();
  for (Eigen::Index i = 0; i < eig.size(); ++i) {
    worst = std::max(worst, discrete ? std::abs(eig(i)) - 1.0 : eig(i).real());
  }
  return worst;  // < 0 when stable
}

// Newton refinement X ← X + Δ with the Fréchet derivative of the residual at X.
RiccatiResult Refine(const Eigen::MatrixXd& A, const Eigen::MatrixXd& B,
                     const Eigen::MatrixXd& Q, const Eigen::MatrixXd& R,
                     const Eigen::MatrixXd& N, Eigen::MatrixXd X, int iterations,
                     bool discrete, const char* who) {
  auto evaluate = [&](const Eigen::MatrixXd& x) {
    return discrete ? EvaluateDare(A, B, Q, R, N, x) : EvaluateCare(A, B, Q, R, N, x);
  };
  Evaluation e = evaluate(X);
  for (int step = 0;
       step < kMaxNewtonSteps && e.relative > 1e-15 && std::isfinite(e.relative);
       ++step) {
    ThrowIfInterrupted();
    if (StabilityMargin(e.closed_loop, discrete) >= 0.0) break;
    const Eigen::MatrixXd d =
        SolveLinearMatrixEquation(e.closed_loop, -e.residual, discrete);
    const Eigen::MatrixXd x_next = X + d;
    Evaluation e_next = evaluate(x_next);
    if (!(e_next.relative < e.relative)) break;
    X = x_next;
    e = std::move(e_next);
    ++iterations;
  }
  if (!(e.relative <= kAcceptResidual)) {
    throw std::runtime_error(std::string(who) +
                             ": no solution found (relative residual " +
                             std::to_string(e.relative) + ")");
  }
  if (StabilityMargin(e.closed_loop, discrete) >= 0.0) {
    throw std::runtime_error(std::string(who) +
                             ": the solution found is not stabilizing");
  }
  return {std::move(X), e.relative, iterations};
}

}  // namespace

RiccatiResult SolveDare(const Eigen::MatrixXd& A, const Eigen::MatrixXd& B,
                        const Eigen::MatrixXd& Q, const Eigen::MatrixXd& R,
                        const Eigen::MatrixXd& N) {
  const Eigen::MatrixXd n_full = CheckInputs(A, B, Q, R, N, "SolveDare");
  const Reduced red = Reduce(A, B, Q, R, n_full);
  CheckStructure(A, B, red, true, "SolveDare");
  int iterations = 0;
  Eigen::MatrixXd X = Doubling(red.A, red.G, red.Q, &iterations);
  if (!X.allFinite()) {
    throw std::runtime_error("SolveDare: the doubling iteration diverged");
  }
  return Refine(A, B, Q, R, n_full, std::move(X), iterations, true, "SolveDare");
}

RiccatiResult SolveCare(const Eigen::MatrixXd& A, const Eigen::MatrixXd& B,
                        const Eigen::MatrixXd& Q, const Eigen::MatrixXd& R,
                        const Eigen::MatrixXd& N) {
  const Eigen::MatrixXd n_full = CheckInputs(A, B, Q, R, N, "SolveCare");
  const Reduced red = Reduce(A, B, Q, R, n_full);
  CheckStructure(A, B, red, false, "SolveCare");
  const Eigen::Index n = A.rows();
  const Eigen::MatrixXd eye = Eigen::MatrixXd::Identity(n, n);
  // Cayley parameter γ > 0 of the order of the Hamiltonian's spectrum; increased when
  // A − γI or the transformed pencil is badly conditioned.
  double gamma = std::max({red.A.norm(), std::sqrt(red.G.norm() * red.Q.norm()), 1e-8});
  Eigen::MatrixXd X;
  int iterations = 0;
  for (int attempt = 0; attempt < 8; ++attempt, gamma *= 1.7) {
    const Eigen::MatrixXd a_g = red.A - gamma * eye;
    Eigen::PartialPivLU<Eigen::MatrixXd> lu_a(a_g);
    if (!(lu_a.rcond() > 1e-12)) continue;
    // W = Aγᵀ + Q̄ Aγ⁻¹ G.
    const Eigen::MatrixXd w = a_g.transpose() + red.Q * lu_a.solve(red.G);
    Eigen::PartialPivLU<Eigen::MatrixXd> lu_w(w);
    if (!(lu_w.rcond() > 1e-12)) continue;
    const Eigen::MatrixXd w_inv = lu_w.inverse();
    const Eigen::MatrixXd a0 = eye + 2.0 * gamma * w_inv.transpose();
    Eigen::MatrixXd g0 = 2.0 * gamma * lu_a.solve(red.G) * w_inv;
    Eigen::MatrixXd h0 = 2.0 * gamma * w_inv * red.Q * lu_a.inverse();
    g0 = 0.5 * (g0 + g0.transpose());
    h0 = 0.5 * (h0 + h0.transpose());
    iterations = 0;
    X = Doubling(a0, g0, h0, &iterations);
    if (X.allFinite()) break;
  }
  if (X.size() == 0 || !X.allFinite()) {
    throw std::runtime_error(
        "SolveCare: the doubling iteration failed for every γ tried");
  }
  return Refine(A, B, Q, R, n_full, std::move(X), iterations, false, "SolveCare");
}

}  // namespace ampc
