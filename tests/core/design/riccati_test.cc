#include "ampc/core/design/riccati.h"

#include <cmath>
#include <random>
#include <stdexcept>
#include <string>

#include <gtest/gtest.h>
#include <Eigen/Eigenvalues>

namespace ampc {
namespace {

Eigen::MatrixXd S(double x) { return Eigen::MatrixXd::Constant(1, 1, x); }

template <typename F>
std::string ThrownMessage(F f) {
  try {
    f();
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "<no std::invalid_argument>";
}

double SpectralRadius(const Eigen::MatrixXd& a) {
  return a.eigenvalues().cwiseAbs().maxCoeff();
}

Eigen::MatrixXd RandomMatrix(int r, int c, std::mt19937* gen) {
  std::normal_distribution<double> n(0.0, 1.0);
  Eigen::MatrixXd m(r, c);
  for (int j = 0; j < c; ++j)
    for (int i = 0; i < r; ++i) m(i, j) = n(*gen);
  return m;
}

// Scalar DARE x = a²x − a²b²x²/(r + b²x) + q, i.e. b²x² + (r − a²r − qb²)x − qr = 0,
// positive root.
TEST(SolveDareTest, ScalarMatchesClosedForm) {
  const double a = 1.7, b = 0.4, q = 2.0, r = 0.3;
  const double p = r - a * a * r - q * b * b;
  const double x = (-p + std::sqrt(p * p + 4 * b * b * q * r)) / (2 * b * b);
  const RiccatiResult res = SolveDare(S(a), S(b), S(q), S(r));
  EXPECT_NEAR(res.X(0, 0), x, 1e-12 * x);
  EXPECT_LT(res.relative_residual, 1e-14);
  EXPECT_GT(res.iterations, 0);
}

// Scalar CARE 2ax − b²x²/r + q = 0: x = r(a + √(a² + b²q/r))/b².
TEST(SolveCareTest, ScalarMatchesClosedForm) {
  for (double a : {-3.0, 0.0, 2.5}) {
    const double b = 0.7, q = 1.5, r = 0.2;
    const double x = r * (a + std::sqrt(a * a + b * b * q / r)) / (b * b);
    const RiccatiResult res = SolveCare(S(a), S(b), S(q), S(r));
    EXPECT_NEAR(res.X(0, 0), x, 1e-12 * x) << "a = " << a;
    EXPECT_LT(res.relative_residual, 1e-14);
  }
}

// The cross term is equivalent to Ā = A − B R⁻¹ Nᵀ, Q̄ = Q − N R⁻¹ Nᵀ without it.
TEST(SolveDareTest, CrossTermEqualsTransformedProblem) {
  std::mt19937 gen(3);
  const Eigen::MatrixXd A = RandomMatrix(4, 4, &gen);
  const Eigen::MatrixXd B = RandomMatrix(4, 2, &gen);
  const Eigen::MatrixXd W = RandomMatrix(6, 6, &gen);
  const Eigen::MatrixXd J = W * W.transpose() + Eigen::MatrixXd::Identity(6, 6);
  const Eigen::MatrixXd Q = J.topLeftCorner(4, 4), N = J.topRightCorner(4, 2),
                        R = J.bottomRightCorner(2, 2);
  const Eigen::MatrixXd rinv_nt = R.llt().solve(N.transpose());
  const RiccatiResult with_n = SolveDare(A, B, Q, R, N);
  const RiccatiResult without = SolveDare(A - B * rinv_nt, B, Q - N * rinv_nt, R);
  EXPECT_LT((with_n.X - without.X).norm(), 1e-10 * without.X.norm());
  const RiccatiResult c_with_n = SolveCare(A, B, Q, R, N);
  const RiccatiResult c_without = SolveCare(A - B * rinv_nt, B, Q - N * rinv_nt, R);
  EXPECT_LT((c_with_n.X - c_without.X).norm(), 1e-10 * c_without.X.norm());
}

// Scaling Q, R, N by α scales X by α (the residual measure is scale invariant).
TEST(SolveDareTest, ScalesWithTheWeights) {
  std::mt19937 gen(5);
  const Eigen::MatrixXd A = RandomMatrix(5, 5, &gen);
  const Eigen::MatrixXd B = RandomMatrix(5, 2, &gen);
  const Eigen::MatrixXd Q = Eigen::MatrixXd::Identity(5, 5);
  const Eigen::MatrixXd R = Eigen::MatrixXd::Identity(2, 2);
  const RiccatiResult x1 = SolveDare(A, B, Q, R);
  for (double alpha : {1e-8, 1e6}) {
    const RiccatiResult xa = SolveDare(A, B, alpha * Q, alpha * R);
    EXPECT_LT((xa.X / alpha - x1.X).norm(), 1e-10 * x1.X.norm()) << alpha;
    EXPECT_LT(xa.relative_residual, 1e-12);
  }
}

// Random 20-state problems: residual, symmetry, positive semidefiniteness, stabilizing.
TEST(SolveDareTest, Random20StateProblemsAreStabilizing) {
  std::mt19937 gen(11);
  for (int trial = 0; trial < 3; ++trial) {
    const Eigen::MatrixXd A = RandomMatrix(20, 20, &gen) / 3.0;
    const Eigen::MatrixXd B = RandomMatrix(20, 4, &gen);
    const Eigen::MatrixXd Cq = RandomMatrix(6, 20, &gen);
    const Eigen::MatrixXd Q =
        Cq.transpose() * Cq + 1e-3 * Eigen::MatrixXd::Identity(20, 20);
    const Eigen::MatrixXd R = 1e-5 * Eigen::MatrixXd::Identity(4, 4);
    const RiccatiResult r = SolveDare(A, B, Q, R);
    EXPECT_LE(r.relative_residual, 1e-9);
    EXPECT_LT((r.X - r.X.transpose()).norm(), 1e-12 * r.X.norm());
    EXPECT_GT(
        Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd>(r.X).eigenvalues().minCoeff(),
        -1e-10 * r.X.norm());
    const Eigen::MatrixXd K =
        (R + B.transpose() * r.X * B).ldlt().solve(B.transpose() * r.X * A);
    EXPECT_LT(SpectralRadius(A - B * K), 1.0);
  }
}

TEST(SolveCareTest, Random20StateProblemsAreStabilizing) {
  std::mt19937 gen(13);
  const Eigen::MatrixXd A = RandomMatrix(20, 20, &gen);
  const Eigen::MatrixXd B = RandomMatrix(20, 3, &gen);
  const Eigen::MatrixXd Q = Eigen::MatrixXd::Identity(20, 20) * 0.01;
  const Eigen::MatrixXd R = Eigen::MatrixXd::Identity(3, 3) * 1e-5;
  const RiccatiResult r = SolveCare(A, B, Q, R);
  EXPECT_LE(r.relative_residual, 1e-9);
  const Eigen::MatrixXd K = R.llt().solve(B.transpose() * r.X);
  EXPECT_LT((A - B * K).eigenvalues().real().maxCoeff(), 0.0);
}

// The paper's inner-loop weights on a 4-state pendulum, with a cross term of zeros given
// explicitly (must equal the empty N).
TEST(SolveDareTest, ExplicitZeroCrossTermEqualsEmpty) {
  Eigen::MatrixXd A(2, 2), B(2, 1);
  A << 1.1, 0.1, 0, 0.9;
  B << 0, 0.1;
  const Eigen::MatrixXd Q = 0.01 * Eigen::MatrixXd::Identity(2, 2);
  const RiccatiResult a = SolveDare(A, B, Q, S(1e-5));
  const RiccatiResult b = SolveDare(A, B, Q, S(1e-5), Eigen::MatrixXd::Zero(2, 1));
  EXPECT_EQ(a.X, b.X);
}

TEST(RiccatiFailureTest, NotStabilizable) {
  Eigen::MatrixXd A(2, 2), B(2, 1);
  A << 2.0, 0, 0, 0.5;  // the unstable mode 2 is not reached by B
  B << 0, 1;
  const Eigen::MatrixXd Q = Eigen::MatrixXd::Identity(2, 2);
  EXPECT_NE(ThrownMessage([&] { SolveDare(A, B, Q, S(1)); }).find("not stabilizable"),
            std::string::npos);
  Eigen::MatrixXd Ac(2, 2);
  Ac << 0.3, 0, 0, -1;  // continuous: unstable 0.3 unreached
  EXPECT_NE(ThrownMessage([&] { SolveCare(Ac, B, Q, S(1)); }).find("not stabilizable"),
            std::string::npos);
}

TEST(RiccatiFailureTest, UnobservableModeOnTheStabilityBoundary) {
  const Eigen::MatrixXd B = Eigen::MatrixXd::Identity(2, 2);
  const Eigen::MatrixXd R = Eigen::MatrixXd::Identity(2, 2);
  Eigen::MatrixXd Q = Eigen::MatrixXd::Zero(2, 2);
  Q(1, 1) = 1.0;
  Eigen::MatrixXd Ad(2, 2);
  Ad << -1.0, 0, 0, 0.5;  // eigenvalue −1 on the unit circle, not seen by Q
  EXPECT_NE(ThrownMessage([&] { SolveDare(Ad, B, Q, R); }).find("unit circle"),
            std::string::npos);
  Eigen::MatrixXd Ac(2, 2);
  Ac << 0.0, 2.0, -2.0, 0.0;  // ±2i, rotated into state 1 and 2 → use Q = 0 on both
  EXPECT_NE(ThrownMessage([&] {
              SolveCare(Ac, B, Eigen::MatrixXd::Zero(2, 2), R);
            }).find("imaginary axis"),
            std::string::npos);
}

TEST(RiccatiFailureTest, BadSizesAndWeights) {
  const Eigen::MatrixXd A = Eigen::MatrixXd::Identity(3, 3) * 0.5;
  const Eigen::MatrixXd B = Eigen::MatrixXd::Ones(3, 1);
  const Eigen::MatrixXd Q = Eigen::MatrixXd::Identity(3, 3);
  EXPECT_NE(ThrownMessage([&] {
              SolveDare(A, Eigen::MatrixXd::Ones(2, 1), Q, S(1));
            }).find("B is 2×1"),
            std::string::npos);
  EXPECT_NE(ThrownMessage([&] {
              SolveDare(A, B, Eigen::MatrixXd::Identity(2, 2), S(1));
            }).find("Q is 2×2, expected 3×3"),
            std::string::npos);
  EXPECT_NE(ThrownMessage([&] {
              SolveDare(A, B, Q, Eigen::MatrixXd::Identity(2, 2));
            }).find("R is 2×2, expected 1×1"),
            std::string::npos);
  EXPECT_NE(ThrownMessage([&] {
              SolveDare(A, B, Q, S(1), Eigen::MatrixXd::Ones(2, 1));
            }).find("N is 2×1"),
            std::string::npos);
  EXPECT_NE(ThrownMessage([&] {
              SolveCare(A, B, Q, S(0.0));
            }).find("R must be positive definite"),
            std::string::npos);
  EXPECT_NE(ThrownMessage([&] {
              SolveDare(A, B, Q, S(-1.0));
            }).find("R must be positive definite"),
            std::string::npos);
  Eigen::MatrixXd q_asym = Q;
  q_asym(0, 1) = 0.3;
  EXPECT_NE(
      ThrownMessage([&] { SolveDare(A, B, q_asym, S(1)); }).find("Q must be symmetric"),
      std::string::npos);
  Eigen::MatrixXd a_nan = A;
  a_nan(1, 1) = std::nan("");
  EXPECT_NE(ThrownMessage([&] { SolveCare(a_nan, B, Q, S(1)); }).find("non-finite"),
            std::string::npos);
  EXPECT_THROW(SolveDare(Eigen::MatrixXd(0, 0), B, Q, S(1)), std::invalid_argument);
}

}  // namespace
}  // namespace ampc
