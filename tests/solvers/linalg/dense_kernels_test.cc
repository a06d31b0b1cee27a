// The small dense kernels of the Riccati engine (dense_kernels_internal.h) against Eigen
// on random blocks inside larger matrices (a leading dimension above the block's rows),
// and the Cholesky factor's refusal of a matrix that is not positive definite; each test
// for both copies of the register-blocked kernels (SSE2, and AVX2 + FMA where the CPU
// has it; elsewhere that half is reported skipped).

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <limits>
#include <string>

#include <Eigen/Dense>

#include "ampc/solvers/linalg/dense_kernels_internal.h"

namespace ampc::internal {
namespace {

// A random symmetric positive definite n × n matrix.
Eigen::MatrixXd RandomSpd(int n) {
  const Eigen::MatrixXd a = Eigen::MatrixXd::Random(n, n);
  return a * a.transpose() + n * Eigen::MatrixXd::Identity(n, n);
}

// The copy under test, passed to each kernel (no global state).
class DenseKernelsTest : public ::testing::TestWithParam<DenseKernels> {
 protected:
  void SetUp() override {
    if (GetParam() == DenseKernels::kAvx2 && !CpuHasAvx2Fma())
      GTEST_SKIP() << "this CPU has no AVX2 + FMA";
  }
};

INSTANTIATE_TEST_SUITE_P(Copies, DenseKernelsTest,
                         ::testing::Values(DenseKernels::kBaseline, DenseKernels::kAvx2),
                         [](const ::testing::TestParamInfo<DenseKernels>& info) {
                           return std::string(
                               info.param == DenseKernels::kAvx2 ? "Avx2Fma" : "Sse2");
                         });

// Column lengths across the 4 × 4 tiles, the blocks of 8 and 12 rows and the last tile
// moved up over rows already stored (n mod 4 ≠ 0).
TEST_P(DenseKernelsTest, CholeskyAndSolvesMatchEigenInsideALargerBlock) {
  std::srand(7);
  for (int n : {1, 2, 3, 7, 18, 36, 70}) {
    const Eigen::MatrixXd spd = RandomSpd(n);
    const int ld = n + 3;  // The block sits at (2, 1) of an ld × (n + 2) matrix.
    Eigen::MatrixXd big = Eigen::MatrixXd::Random(ld, n + 2);
    const Eigen::MatrixXd outside = big;
    big.block(2, 1, n, n) = spd;
    double* a = big.data() + 2 + 1 * ld;
    ASSERT_TRUE(CholeskyLower(GetParam(), a, ld, n)) << "n = " << n;
    const Eigen::MatrixXd l_ref = spd.llt().matrixL();
    const Eigen::MatrixXd l = big.block(2, 1, n, n).triangularView<Eigen::Lower>();
    EXPECT_LT((l - l_ref).lpNorm<Eigen::Infinity>(), 1e-12 * n) << "n = " << n;
    // The strict upper triangle and everything outside the block are left alone.
    for (int j = 0; j < n + 2; ++j) {
      for (int i = 0; i < ld; ++i) {
        const bool in_lower = j >= 1 && j <= n && i >= 2 && i < n + 2 && i - 2 >= j - 1;
        if (!in_lower) {
          const double expected =
              j >= 1 && j <= n && i >= 2 && i < n + 2 ? spd(i - 2, j - 1) : outside(i, j);
          EXPECT_EQ(big(i, j), expected) << "n = " << n << " at " << i << ", " << j;
        }
      }
    }
    const Eigen::VectorXd b = Eigen::VectorXd::Random(n);
    Eigen::VectorXd v = b;
    LowerSolve(a, ld, n, v.data());
    EXPECT_LT((l_ref * v - b).lpNorm<Eigen::Infinity>(), 1e-12 * n);
    v = b;
    LowerTransposeSolve(a, ld, n, v.data());
    EXPECT_LT((l_ref.transpose() * v - b).lpNorm<Eigen::Infinity>(), 1e-12 * n);
    v = b;
    CholeskySolve(a, ld, n, v.data());
    EXPECT_LT((spd * v - b).lpNorm<Eigen::Infinity>(),
              1e-10 * n * b.lpNorm<Eigen::Infinity>());
  }
}

TEST_P(DenseKernelsTest, CholeskyRefusesAMatrixThatIsNotPositiveDefinite) {
  Eigen::MatrixXd a(3, 3);
  a << 4, 2, 0, 2, 1, 0, 0, 0, 1;  // Singular: the second pivot is 0.
  EXPECT_FALSE(CholeskyLower(GetParam(), a.data(), 3, 3));
  a << 4, 2, 0, 2, -1, 0, 0, 0, 1;  // Indefinite.
  EXPECT_FALSE(CholeskyLower(GetParam(), a.data(), 3, 3));
  a = Eigen::MatrixXd::Identity(3, 3);
  a(2, 2) = std::numeric_limits<double>::quiet_NaN();  // Eigen's LLT takes this one.
  EXPECT_FALSE(CholeskyLower(GetParam(), a.data(), 3, 3));
  a = Eigen::MatrixXd::Identity(3, 3);
  EXPECT_TRUE(CholeskyLower(GetParam(), a.data(), 3, 3));
}

// The tiled path: a pivot that is not positive inside a 4 × 4 diagonal tile and in the
// last n mod 4 columns is refused; NaNs in the strict upper triangle (read into lanes
// the factor drops) change no entry of the factor.
TEST_P(DenseKernelsTest, CholeskyTilesRefuseBadPivotsAndIgnoreTheUpperTriangle) {
  std::srand(5);
  for (int n : {4, 9, 18, 22}) {
    const Eigen::MatrixXd spd = RandomSpd(n);
    for (int bad : {1, n - 1}) {
      // Row and column `bad` of the Gram form made dependent on the first: pivot ≤ 0.
      Eigen::MatrixXd a = spd;
      a.row(bad) = a.row(0);
      a.col(bad) = a.col(0);
      a(bad, bad) = a(0, 0) - 1.0;  // Its Schur complement in [0, bad] is −1.
      EXPECT_FALSE(CholeskyLower(GetParam(), a.data(), n, n)) << n << ", " << bad;
    }
    Eigen::MatrixXd clean = spd, dirty = spd;
    for (int j = 1; j < n; ++j) {
      for (int i = 0; i < j; ++i) dirty(i, j) = std::numeric_limits<double>::quiet_NaN();
    }
    ASSERT_TRUE(CholeskyLower(GetParam(), clean.data(), n, n));
    ASSERT_TRUE(CholeskyLower(GetParam(), dirty.data(), n, n));
    for (int j = 0; j < n; ++j) {
      for (int i = j; i < n; ++i) EXPECT_EQ(dirty(i, j), clean(i, j)) << n << ": " << i;
    }
  }
}

TEST_P(DenseKernelsTest, DotAndAxpyMatchEigen) {
  std::srand(11);
  const Eigen::VectorXd x = Eigen::VectorXd::Random(13), y = Eigen::VectorXd::Random(13);
  EXPECT_NEAR(Dot(x.data(), y.data(), 13), x.dot(y), 1e-14);
  EXPECT_EQ(Dot(x.data(), y.data(), 0), 0.0);
  Eigen::VectorXd z = y;
  Axpy(-2.5, x.data(), 13, z.data());
  EXPECT_LT((z - (y - 2.5 * x)).lpNorm<Eigen::Infinity>(), 1e-15);
}

// The register-blocked kernels at sizes around their blocks of four and eight rows,
// inside larger matrices: AddGramLower and SubtractGramLower write only the lower
// triangle of h, MultiplyByLower ignores whatever sits in l's strict upper triangle;
// MultiplyAdd and ColumnDots with 0 to 17 columns.
TEST_P(DenseKernelsTest, BlockedGramUpdateAndProductsMatchEigen) {
  std::srand(13);
  for (const bool subtract : {false, true}) {
    for (int n : {1, 3, 4, 5, 8, 12, 18, 21}) {
      for (int k : {0, 1, 2, 5, 28}) {
        const int ld = n + 2, ldw = n + 3;
        Eigen::MatrixXd h = Eigen::MatrixXd::Random(ld, n);
        const Eigen::MatrixXd h0 = h;
        const Eigen::MatrixXd w = Eigen::MatrixXd::Random(ldw, std::max(k, 1));
        if (subtract) {
          SubtractGramLower(GetParam(), h.data(), ld, n, w.data(), ldw, k);
        } else {
          AddGramLower(GetParam(), h.data(), ld, n, w.data(), ldw, k);
        }
        const Eigen::MatrixXd wk = w.topLeftCorner(n, k);
        const Eigen::MatrixXd gram = wk * wk.transpose();
        const Eigen::MatrixXd expected = h0.topRows(n) + (subtract ? -gram : gram);
        for (int j = 0; j < n; ++j) {
          for (int i = 0; i < ld; ++i) {
            const double want = i >= j && i < n ? expected(i, j) : h0(i, j);
            EXPECT_NEAR(h(i, j), want, subtract ? 1e-13 : 1e-13 * (1 + k))
                << (subtract ? "minus" : "plus") << ", n = " << n << ", k = " << k
                << " at " << i << ", " << j;
          }
        }
      }
    }
  }
  for (int m : {1, 3, 4, 5, 7, 12, 18}) {
    for (int n : {0, 1, 5, 17}) {
      const int lda = m + 2;
      const Eigen::MatrixXd a = Eigen::MatrixXd::Random(lda, std::max(n, 1));
      const Eigen::VectorXd x = Eigen::VectorXd::Random(std::max(n, 1));
      const Eigen::VectorXd y0 = Eigen::VectorXd::Random(m);
      Eigen::VectorXd y = y0;
      MultiplyAdd(GetParam(), a.data(), lda, m, n, x.data(), y.data());
      const Eigen::VectorXd expected = y0 + a.topLeftCorner(m, n) * x.head(n);
      EXPECT_LT((y - expected).lpNorm<Eigen::Infinity>(), 1e-13 * (1 + n))
          << "m = " << m << ", n = " << n;
      Eigen::VectorXd dots = Eigen::VectorXd::Constant(n + 1, 7.0);  // One past the end.
      ColumnDots(GetParam(), a.data(), lda, m, n, y0.data(), dots.data());
      const Eigen::VectorXd want = a.topLeftCorner(m, n).transpose() * y0;
      EXPECT_LT((dots.head(n) - want).lpNorm<Eigen::Infinity>(), 1e-13 * m)
          << "m = " << m << ", n = " << n;
      EXPECT_EQ(dots[n], 7.0);
    }
  }
  for (int m : {1, 3, 4, 7, 12, 18}) {
    for (int n : {1, 3, 4, 5, 17}) {
      const int ldg = m + 1, ldl = n + 2, ldv = m + 3;
      const Eigen::MatrixXd g = Eigen::MatrixXd::Random(ldg, n);
      Eigen::MatrixXd l = Eigen::MatrixXd::Random(ldl, n);  // Upper part: noise.
      Eigen::MatrixXd v = Eigen::MatrixXd::Random(ldv, n);
      const Eigen::MatrixXd v0 = v;
      MultiplyByLower(GetParam(), g.data(), ldg, m, l.data(), ldl, n, v.data(), ldv);
      const Eigen::MatrixXd lower = l.topRows(n).triangularView<Eigen::Lower>();
      const Eigen::MatrixXd expected = g.topRows(m) * lower;
      for (int j = 0; j < n; ++j) {
        for (int i = 0; i < ldv; ++i) {
          const double want = i < m ? expected(i, j) : v0(i, j);
          EXPECT_NEAR(v(i, j), want, 1e-13 * n)
              << "m = " << m << ", n = " << n << " at " << i << ", " << j;
        }
      }
    }
  }
}

// The AVX2 + FMA copy is the start-up choice exactly where the CPU has it, unless the
// environment asks for the baseline; the choice is made once.
TEST(DenseKernelsChoiceTest, DefaultsToAvx2WhereTheCpuHasIt) {
  const char* env = std::getenv("AMPC_DENSE_KERNELS");
  const bool baseline = env != nullptr && std::strcmp(env, "baseline") == 0;
  EXPECT_EQ(StartupDenseKernels() == DenseKernels::kAvx2, CpuHasAvx2Fma() && !baseline);
  EXPECT_EQ(StartupDenseKernels(), StartupDenseKernels());
}

}  // namespace
}  // namespace ampc::internal
