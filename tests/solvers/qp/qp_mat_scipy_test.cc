// ReadQpMatFile on files scipy.io.savemat writes (tests/solvers/data/qp_mat/
// write_scipy_round_trip.py, run at test time): P and A with 0, 1 and many nonzeros, the
// one-nonzero row index a 4-byte small data element, compressed or not; and corrupt
// compressed-column structures refused naming the variable.

#include <sys/wait.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <string>

#include <gtest/gtest.h>

#include "ampc/common/input_error.h"
#include "ampc/solvers/qp/qp_mat_file.h"
#include "ampc/solvers/qp/qp_problem.h"

namespace ampc {
namespace {

namespace fs = std::filesystem;

class QpMatScipyTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    folder_ = new fs::path(fs::temp_directory_path() /
                           ("ampc_qp_mat_scipy_" + std::to_string(::getpid())));
    fs::create_directories(*folder_);
    const std::string script = std::string(AMPC_TEST_DATA_DIR) +
                               "/solvers/data/qp_mat/write_scipy_round_trip.py";
    const std::string command =
        std::string(AMPC_TEST_PYTHON) + " '" + script + "' '" + folder_->string() + "'";
    status_ = std::system(command.c_str());
  }
  static void TearDownTestSuite() {
    std::error_code ec;
    fs::remove_all(*folder_, ec);
    delete folder_;
  }
  void SetUp() override {
    ASSERT_TRUE(WIFEXITED(status_) && WEXITSTATUS(status_) == 0)
        << "python3 with scipy (scripts/bootstrap) could not write the files";
  }

  static fs::path File(const std::string& name) { return *folder_ / (name + ".mat"); }

  static fs::path* folder_;
  static int status_;
};

fs::path* QpMatScipyTest::folder_ = nullptr;
int QpMatScipyTest::status_ = -1;

// The parts every problem of the script shares.
void ExpectCommon(const QpProblem& p) {
  ASSERT_EQ(p.n(), 3);
  ASSERT_EQ(p.m(), 2);
  EXPECT_EQ(p.q, Eigen::Vector3d(1.0, -2.0, 0.5));
  EXPECT_EQ(p.l(0), -1.0);
  EXPECT_LE(p.l(1), -kQpInfinity);
  EXPECT_EQ(p.u, Eigen::Vector2d(1.0, 4.0));
  EXPECT_EQ(p.r, 0.25);
  EXPECT_EQ(ValidateQpProblem(p), "");
}

TEST_F(QpMatScipyTest, NoNonzeros) {
  for (const char* name : {"nnz0", "nnz0_z"}) {
    SCOPED_TRACE(name);
    const QpProblem p = ReadQpMatFile(File(name));
    ExpectCommon(p);
    EXPECT_EQ(p.P.ToDense(), Eigen::MatrixXd::Zero(3, 3));
    EXPECT_EQ(p.A.ToDense(), Eigen::MatrixXd::Zero(2, 3));
  }
}

TEST_F(QpMatScipyTest, OneNonzeroIsASmallDataElement) {
  for (const char* name : {"nnz1", "nnz1_z"}) {
    SCOPED_TRACE(name);
    const QpProblem p = ReadQpMatFile(File(name));
    ExpectCommon(p);
    Eigen::MatrixXd P = Eigen::MatrixXd::Zero(3, 3);
    P(1, 1) = 2.5;
    Eigen::MatrixXd A = Eigen::MatrixXd::Zero(2, 3);
    A(1, 2) = -1.0;
    EXPECT_EQ(p.P.ToDense(), P);
    EXPECT_EQ(p.A.ToDense(), A);
  }
}

TEST_F(QpMatScipyTest, ManyNonzeros) {
  for (const char* name : {"many", "many_z"}) {
    SCOPED_TRACE(name);
    const QpProblem p = ReadQpMatFile(File(name));
    ExpectCommon(p);
    Eigen::Matrix3d P;
    P << 4, 1, 0, 1, 3, 0.5, 0, 0.5, 2;
    Eigen::Matrix<double, 2, 3> A;
    A << 1, 0, 2, 0, -3, 1;
    EXPECT_EQ(p.P.ToDense(), Eigen::MatrixXd(P));
    EXPECT_EQ(p.A.ToDense(), Eigen::MatrixXd(A));
  }
}

// Row indices out of order within a column (as 29 Maros–Meszaros files store them) are
// read into their places.
TEST_F(QpMatScipyTest, UnsortedRowIndicesAreRead) {
  const QpProblem p = ReadQpMatFile(File("ir_not_increasing"));
  Eigen::Matrix<double, 2, 3> A;
  A << 2, 0, 0, 1, 0, 3;
  EXPECT_EQ(p.A.ToDense(), Eigen::MatrixXd(A));
}

TEST_F(QpMatScipyTest, CorruptColumnStructureRefused) {
  const std::pair<const char*, const char*> cases[] = {
      {"jc_from_1", "first column pointer is 1"},
      {"jc_decreasing", "decreasing column pointer"},
      {"ir_repeated", "row index 1 repeated in column 0"},
      {"ir_out_of_range", "row index out of range"},
  };
  for (const auto& [name, problem] : cases) {
    SCOPED_TRACE(name);
    try {
      ReadQpMatFile(File(name));
      ADD_FAILURE() << "no exception";
    } catch (const InputError& e) {
      EXPECT_EQ(e.file(), File(name).string());
      EXPECT_EQ(e.field(), "A");
      EXPECT_NE(e.problem().find(problem), std::string::npos) << e.what();
    }
  }
}

}  // namespace
}  // namespace ampc
