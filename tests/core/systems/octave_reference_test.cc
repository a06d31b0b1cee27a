// Compares the linear-systems numerics with GNU Octave's control package.
// Provenance: fixtures/linear_systems.json, written by fixtures/make_fixtures.m (GNU
// Octave 7.3.0, control 3.4.0; numbers printed with %.17g). Tolerance: relative Frobenius
// error ≤ 1e-8 for Riccati solutions, gains and covariances, ≤ 1e-12 for c2d; Riccati
// relative residuals (as defined in riccati.h) ≤ 1e-9.

#include <algorithm>
#include <complex>
#include <fstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "ampc/core/design/lqr.h"
#include "ampc/core/design/riccati.h"
#include "ampc/core/estimation/kalman.h"
#include "ampc/core/systems/discretize.h"

namespace ampc {
namespace {

constexpr double kTol = 1e-8;
constexpr double kResidualTol = 1e-9;

const nlohmann::json& Fixture() {
  static const nlohmann::json j = [] {
    std::ifstream in(AMPC_TEST_DATA_DIR "/core/fixtures/linear_systems.json");
    if (!in) throw std::runtime_error("cannot open linear_systems.json");
    return nlohmann::json::parse(in);
  }();
  return j;
}

Eigen::MatrixXd Mat(const nlohmann::json& m) {
  const int r = m.at("r").get<int>();
  const int c = m.at("c").get<int>();
  const std::vector<double> v = m.at("v").get<std::vector<double>>();
  if (static_cast<int>(v.size()) != r * c) throw std::runtime_error("bad fixture matrix");
  return r * c == 0 ? Eigen::MatrixXd(r, c)
                    : Eigen::MatrixXd(Eigen::Map<const Eigen::MatrixXd>(v.data(), r, c));
}

double RelErr(const Eigen::MatrixXd& x, const Eigen::MatrixXd& ref) {
  EXPECT_EQ(x.rows(), ref.rows());
  EXPECT_EQ(x.cols(), ref.cols());
  if (x.rows() != ref.rows() || x.cols() != ref.cols()) return 1.0;
  const double scale = ref.norm();
  return scale > 0 ? (x - ref).norm() / scale : (x - ref).norm();
}

std::vector<std::complex<double>> Sorted(const Eigen::VectorXcd& v) {
  std::vector<std::complex<double>> s(v.data(), v.data() + v.size());
  std::sort(s.begin(), s.end(), [](auto a, auto b) {
    return a.real() != b.real() ? a.real() < b.real() : a.imag() < b.imag();
  });
  return s;
}

void ExpectSamePoles(const Eigen::VectorXcd& got, const nlohmann::json& ref) {
  const Eigen::VectorXcd want =
      Mat(ref.at("re")).col(0).cast<std::complex<double>>() +
      std::complex<double>(0, 1) * Mat(ref.at("im")).col(0).cast<std::complex<double>>();
  ASSERT_EQ(got.size(), want.size());
  // Poles are matched greedily (conjugate pairs and close real parts sort unstably).
  std::vector<std::complex<double>> w = Sorted(want);
  const double scale = std::max(1.0, want.cwiseAbs().maxCoeff());
  for (Eigen::Index i = 0; i < got.size(); ++i) {
    auto best = std::min_element(w.begin(), w.end(), [&](auto a, auto b) {
      return std::abs(a - got(i)) < std::abs(b - got(i));
    });
    EXPECT_LT(std::abs(*best - got(i)), kTol * scale) << got(i);
    w.erase(best);
  }
}

class OctaveReference : public ::testing::TestWithParam<int> {
 protected:
  const nlohmann::json& sys() const { return Fixture().at("systems").at(GetParam()); }
  Eigen::MatrixXd M(const char* name) const { return Mat(sys().at(name)); }
};

TEST_P(OctaveReference, CareAndLqr) {
  const RiccatiResult r = SolveCare(M("A"), M("B"), M("Q"), M("R"), M("N"));
  EXPECT_LT(RelErr(r.X, M("care_X")), kTol);
  EXPECT_LE(r.relative_residual, kResidualTol);
  const LqrResult lqr = Lqr(M("A"), M("B"), M("Q"), M("R"), M("N"));
  EXPECT_LT(RelErr(lqr.K, M("lqr_K")), kTol);
  EXPECT_LT(RelErr(lqr.S, M("lqr_S")), kTol);
  ExpectSamePoles(lqr.closed_loop_poles, sys().at("lqr_poles"));
}

TEST_P(OctaveReference, C2dZohAndTustin) {
  const StateSpace c = MakeStateSpace(M("A"), M("B"), M("C"), M("D"));
  const double ts = sys().at("ts").get<double>();
  const StateSpace z = DiscretizeZoh(c, ts);
  EXPECT_LT(RelErr(z.A, M("zoh_A")), 1e-12);
  EXPECT_LT(RelErr(z.B, M("zoh_B")), 1e-12);
  EXPECT_LT(RelErr(z.C, M("zoh_C")), 1e-12);
  EXPECT_LT(RelErr(z.D, M("zoh_D")), 1e-12);
  const StateSpace t = DiscretizeTustin(c, ts);
  EXPECT_LT(RelErr(t.A, M("tustin_A")), 1e-12);
  EXPECT_LT(RelErr(t.B, M("tustin_B")), 1e-12);
  EXPECT_LT(RelErr(t.C, M("tustin_C")), 1e-12);
  EXPECT_LT(RelErr(t.D, M("tustin_D")), 1e-12);
  EXPECT_EQ(t.ts, ts);
}

TEST_P(OctaveReference, DareAndDlqr) {
  const Eigen::MatrixXd a = M("zoh_A");
  const Eigen::MatrixXd b = M("zoh_B");
  const RiccatiResult r = SolveDare(a, b, M("Q"), M("R"), M("N"));
  EXPECT_LT(RelErr(r.X, M("dare_X")), kTol);
  EXPECT_LE(r.relative_residual, kResidualTol);
  const LqrResult lqr = Dlqr(a, b, M("Q"), M("R"), M("N"));
  EXPECT_LT(RelErr(lqr.K, M("dlqr_K")), kTol);
  EXPECT_LT(RelErr(lqr.S, M("dlqr_S")), kTol);
  ExpectSamePoles(lqr.closed_loop_poles, sys().at("dlqr_poles"));
}

TEST_P(OctaveReference, KalmanGains) {
  const KalmanGainResult d =
      Dlqe(M("zoh_A"), M("G"), M("zoh_C"), M("Qn"), M("Rn"), M("Nn"));
  EXPECT_LT(RelErr(d.M, M("dlqe_M")), kTol);
  EXPECT_LT(RelErr(d.P, M("dlqe_P")), kTol);
  EXPECT_LT(RelErr(d.Z, M("dlqe_Z")), kTol);
  EXPECT_LT(RelErr(d.L, M("kalman_L")), kTol);
  EXPECT_LT(RelErr(d.P, M("kalman_P")), kTol);
  const KalmanGainResult c = Lqe(M("A"), M("G"), M("C"), M("Qn"), M("Rn"), M("Nn"));
  EXPECT_LT(RelErr(c.L, M("lqe_L")), kTol);
  EXPECT_LT(RelErr(c.P, M("lqe_P")), kTol);
  EXPECT_EQ(c.M.size(), 0);
  EXPECT_EQ(c.Z.size(), 0);
}

TEST_P(OctaveReference, LqiContinuousAndDiscrete) {
  const Eigen::MatrixXd kc = M("lqi_K");
  const Eigen::MatrixXd kd = M("dlqi_K");
  const int ny = static_cast<int>(M("C").rows());
  const int nx = static_cast<int>(M("A").rows());
  Eigen::MatrixXd qa = Eigen::MatrixXd::Identity(nx + ny, nx + ny);
  qa.topLeftCorner(nx, nx) = M("Q");
  const StateSpace c = MakeStateSpace(M("A"), M("B"), M("C"), M("D"));
  const StateSpace d = MakeStateSpace(M("zoh_A"), M("zoh_B"), M("zoh_C"), M("zoh_D"),
                                      sys().at("ts").get<double>());
  if (kc.size() == 0) {
    // Octave found the augmented pair uncontrollable (a plant zero at s = 0).
    EXPECT_THROW(Lqi(c, qa, M("R")), std::invalid_argument);
    return;
  }
  EXPECT_LT(RelErr(Lqi(c, qa, M("R")).K, kc), kTol);
  EXPECT_LT(RelErr(Lqi(d, qa, M("R")).K, kd), kTol);
}

TEST_P(OctaveReference, SteadyStateFilterMatchesOctaveEstimOnSimulatedRun) {
  const StateSpace d = MakeStateSpace(M("zoh_A"), M("zoh_B"), M("zoh_C"), M("zoh_D"),
                                      sys().at("ts").get<double>());
  SteadyStateKalmanFilter f(d, M("G"), M("Qn"), M("Rn"), M("Nn"));
  const Eigen::MatrixXd u = M("sim_u");
  const Eigen::MatrixXd y = M("sim_y");
  const Eigen::MatrixXd xhat = M("sim_xhat");
  ASSERT_EQ(xhat.cols(), d.nx());
  const double scale = std::max(1e-300, xhat.cwiseAbs().maxCoeff());
  double worst = 0.0;
  for (Eigen::Index k = 0; k < u.rows(); ++k) {
    worst = std::max(worst,
                     (f.x_predicted() - xhat.row(k).transpose()).cwiseAbs().maxCoeff());
    const Eigen::VectorXd uk = u.row(k).transpose();
    f.Correct(y.row(k).transpose(), uk);
    f.Predict(uk);
  }
  EXPECT_LT(worst / scale, kTol) << "over " << u.rows() << " steps";
}

std::string SystemName(const ::testing::TestParamInfo<int>& info) {
  return Fixture().at("systems").at(info.param).at("name").get<std::string>();
}

INSTANTIATE_TEST_SUITE_P(
    Fixtures, OctaveReference,
    ::testing::Range(0, static_cast<int>(Fixture().at("systems").size())), SystemName);

TEST(OctaveReferenceFixture, HasTheRequiredSystems) {
  EXPECT_GE(Fixture().at("systems").size(), 10u);
  bool has_paper = false;
  for (const auto& s : Fixture().at("systems"))
    has_paper |= s.at("name") == "pendulum_paper";
  EXPECT_TRUE(has_paper);
}

}  // namespace
}  // namespace ampc
