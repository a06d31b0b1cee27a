// ReadQpMatFile on fixtures written by tests/solvers/data/qp_mat/make_fixtures.m
// (GNU Octave) and on real files of the benchmark sets.

#include "ampc/solvers/qp/qp_mat_file.h"

#include <filesystem>
#include <string>

#include <gtest/gtest.h>

#include "ampc/common/input_error.h"
#include "ampc/solvers/qp/qp_problem.h"

namespace ampc {
namespace {

const std::filesystem::path kFixtures =
    std::filesystem::path(AMPC_TEST_DATA_DIR) / "solvers" / "data" / "qp_mat";
const std::filesystem::path kData = std::filesystem::path(AMPC_DATA_DIR);

// The fixture problem of make_fixtures.m.
void ExpectFixtureProblem(const QpProblem& p) {
  ASSERT_EQ(p.n(), 2);
  ASSERT_EQ(p.m(), 3);
  Eigen::Matrix2d P;
  P << 4, 1, 1, 2;
  Eigen::Matrix<double, 3, 2> A;
  A << 1, 1, 1, 0, 0, 1;
  EXPECT_FALSE(p.P.is_dense());
  EXPECT_FALSE(p.A.is_dense());
  EXPECT_EQ(p.P.ToDense(), Eigen::MatrixXd(P));
  EXPECT_EQ(p.A.ToDense(), Eigen::MatrixXd(A));
  EXPECT_EQ(p.q, Eigen::Vector2d(1, 1));
  EXPECT_EQ(p.l, Eigen::Vector3d(1, 0, 0));
  EXPECT_EQ(p.u, Eigen::Vector3d(1, 0.7, 1e20));
  EXPECT_EQ(p.r, 0.5);
  EXPECT_EQ(ValidateQpProblem(p), "");
}

TEST(QpMatFileTest, SparseLayout) {
  const QpProblem p = ReadQpMatFile(kFixtures / "sparse_ok.mat");
  EXPECT_EQ(p.name, "sparse_ok");
  ExpectFixtureProblem(p);
}

TEST(QpMatFileTest, DenseMatricesRowVectorsAndOtherClasses) {
  ExpectFixtureProblem(ReadQpMatFile(kFixtures / "dense_ok.mat"));
}

// Expects InputError whose message names the file and contains `field` and `problem`.
void ExpectInputError(const std::string& file, const std::string& field,
                      const std::string& problem) {
  const std::filesystem::path path = kFixtures / file;
  try {
    ReadQpMatFile(path);
    ADD_FAILURE() << file << ": no exception";
  } catch (const InputError& e) {
    EXPECT_EQ(e.file(), path.string());
    EXPECT_EQ(e.field(), field) << e.what();
    EXPECT_NE(e.problem().find(problem), std::string::npos) << e.what();
  }
}

TEST(QpMatFileTest, BadFilesNameFileFieldAndProblem) {
  ExpectInputError("missing_q.mat", "q", "missing field");
  ExpectInputError("short_u.mat", "u", "expected 3");
  ExpectInputError("wide_A.mat", "A", "expected 3×2");
  ExpectInputError("complex_q.mat", "q", "complex");
  ExpectInputError("char_r.mat", "r", "numeric");
  ExpectInputError("wrong_n.mat", "n", "q has 2 entries");
  ExpectInputError("l_above_u.mat", "l", "l > u at row 1");
  ExpectInputError("not_a_mat.mat", "", "not a readable");
  ExpectInputError("no_such_file.mat", "", "no such file");
}

TEST(QpMatFileTest, MarosMeszarosHs21) {
  // HS21: n = 2, one general constraint and the two variable bounds (the identity rows
  // the README describes), r = −100 so that f* = −99.96.
  const QpProblem p = ReadQpMatFile(kData / "maros_meszaros" / "HS21.mat");
  ASSERT_EQ(p.n(), 2);
  ASSERT_EQ(p.m(), 3);
  const Eigen::MatrixXd A = p.A.ToDense();
  EXPECT_EQ(A.bottomRows(2), Eigen::MatrixXd(Eigen::Matrix2d::Identity()));
  EXPECT_EQ(ValidateQpProblem(p), "");
  EXPECT_DOUBLE_EQ(p.r, -100.0);
}

// Every file of both benchmark sets reads and holds a valid problem (the reader's checks
// must not refuse what the sets store, such as row indices out of order in a column).
TEST(QpMatFileTest, EveryBenchmarkFileReads) {
  int files = 0;
  for (const char* set : {"maros_meszaros", "mpc_qpbenchmark"}) {
    for (const auto& entry : std::filesystem::directory_iterator(kData / set)) {
      if (entry.path().extension() != ".mat") continue;
      SCOPED_TRACE(entry.path().string());
      ++files;
      try {
        const QpProblem p = ReadQpMatFile(entry.path());
        EXPECT_EQ(ValidateQpProblem(p), "");
      } catch (const InputError& e) {
        ADD_FAILURE() << e.what();
      }
    }
  }
  EXPECT_EQ(files, 125 + 62);
}

TEST(QpMatFileTest, MpcBenchmarkFile) {
  const QpProblem p = ReadQpMatFile(kData / "mpc_qpbenchmark" / "LIPMWALK0.mat");
  EXPECT_EQ(p.n(), 16);
  EXPECT_GT(p.m(), 0);
  EXPECT_EQ(p.A.cols(), 16);
  EXPECT_EQ(ValidateQpProblem(p), "");
}

}  // namespace
}  // namespace ampc
