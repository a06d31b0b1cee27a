#include "ampc/identification/identify_log.h"

#include <random>
#include <sstream>
#include <stdexcept>
#include <string>

#include <gtest/gtest.h>

#include "ampc/common/input_error.h"
#include "support/sim_util.h"

namespace ampc {
namespace {

using testing_util::GaussianMatrix;

// A log of two segments of `n` samples each, ρ = 0.2 kg then 0.4 kg, from two stable
// second-order models driven by white noise, with a little output noise.
LogData NoisyTwoSegmentLog(int n) {
  Eigen::VectorXd a(2), b(2);
  a << -1.8, 0.85;
  b << 0.5, 0.3;
  const StateSpace light = ObserverCanonicalModel(a, b, 0.01);
  a << -1.7, 0.80;
  b << 0.4, 0.2;
  const StateSpace heavy = ObserverCanonicalModel(a, b, 0.01);
  std::mt19937 rng(7);
  LogData log;
  log.file = "two.csv";
  log.ts = 0.01;
  log.t = Eigen::VectorXd::LinSpaced(2 * n, 0.0, 0.01 * (2 * n - 1));
  log.u = GaussianMatrix(2 * n, 1, 1.0, &rng);
  const Eigen::MatrixXd e = GaussianMatrix(2 * n, 1, 1e-3, &rng);
  log.y.resize(2 * n, 1);
  log.rho.resize(2 * n);
  log.input_names = {"u"};
  log.output_names = {"theta_cog"};
  log.schedule_name = "payload";
  Eigen::VectorXd x = Eigen::VectorXd::Zero(2);
  for (int k = 0; k < 2 * n; ++k) {
    const StateSpace& m = k < n ? light : heavy;
    log.rho(k) = k < n ? 0.2 : 0.4;
    log.y(k, 0) = (m.C * x)(0) + e(k, 0);
    x = m.A * x + m.B * log.u(k, 0);
  }
  return log;
}

TEST(IdentifyLogTest, HoldsOutValidatesAndScansOrders) {
  const LogData log = NoisyTwoSegmentLog(600);
  IdentifyLogOptions o;
  o.order_scan = 3;
  int checkpoints = 0;
  o.checkpoint = [&checkpoints] { ++checkpoints; };
  const LogIdentification r = IdentifyLog(log, o);
  // 30 % of each segment held out; the file says how many samples were fitted.
  EXPECT_EQ(r.split.fit.samples(), 2 * 420);
  ASSERT_EQ(r.split.held_out.size(), 2u);
  EXPECT_NE(r.file.source.find("(840 samples fitted, 360 held out)"), std::string::npos);
  ASSERT_TRUE(r.blackbox.has_value());
  EXPECT_FALSE(r.greybox.has_value());
  EXPECT_EQ(r.identified_points, 2);
  // Each point is validated on its own held-out segment, and the figures are those
  // written into the file's fit map.
  ASSERT_EQ(r.validation.size(), 2u);
  for (std::size_t i = 0; i < 2; ++i) {
    const PointValidation& v = r.validation[i];
    EXPECT_DOUBLE_EQ(v.rho, i == 0 ? 0.2 : 0.4);
    ASSERT_EQ(v.runs.size(), 1u);
    ASSERT_EQ(v.outputs.size(), 1u);
    EXPECT_GT(v.outputs[0].one_step_fit, 90.0);
    EXPECT_GT(v.outputs[0].k_step_fit, 80.0);
    const LpvFilePoint& p = r.file.points[i];
    EXPECT_EQ(p.fit.at("theta_cog.validation.one_step_fit"), v.outputs[0].one_step_fit);
    EXPECT_EQ(p.fit.at("theta_cog.validation.k_step_fit"), v.outputs[0].k_step_fit);
    EXPECT_EQ(p.fit.at("validation.samples"), v.runs[0].samples);
    EXPECT_EQ(p.fit.at("validation.k_steps"), 20.0);
  }
  // Orders 1..3, a checkpoint before each; order 1 cannot follow a second-order plant.
  ASSERT_EQ(r.order_scan.size(), 3u);
  EXPECT_EQ(checkpoints, 3);
  for (int n = 1; n <= 3; ++n) EXPECT_EQ(r.order_scan[n - 1].order, n);
  EXPECT_GT(r.order_scan[1].one_step, 90.0);
  EXPECT_LT(r.order_scan[0].k_step, r.order_scan[1].k_step);

  std::ostringstream csv;
  WriteValidationCsv(csv, r);
  EXPECT_EQ(csv.str().rfind("rho,output,k,y,one_step,k_step\n0.2,theta_cog,0,", 0), 0u);
  std::ostringstream scan;
  WriteOrderScanCsv(scan, r.order_scan, 20);
  std::istringstream lines(scan.str());
  int rows = 0;
  for (std::string line; std::getline(lines, line);) ++rows;
  EXPECT_EQ(rows, 4);  // header and three orders
}

TEST(IdentifyLogTest, WithoutHeldOutDataValidatesNothing) {
  IdentifyLogOptions o;
  o.validation_fraction = 0.0;
  const LogIdentification r = IdentifyLog(NoisyTwoSegmentLog(300), o);
  EXPECT_TRUE(r.validation.empty());
  EXPECT_EQ(r.split.fit.samples(), 600);
  EXPECT_EQ(r.file.points[0].fit.count("validation.samples"), 0u);
}

TEST(IdentifyLogTest, AConstantInputIsAnExcitationTooWeak) {
  LogData log = NoisyTwoSegmentLog(300);
  log.u.bottomRows(300).setConstant(0.5);
  try {
    IdentifyLog(log, {});
    FAIL() << "expected an InputError";
  } catch (const InputError& e) {
    EXPECT_EQ(e.file(), "two.csv");
    EXPECT_NE(
        std::string(e.what()).find("u: is constant on t = [3, 5.99] s (rho = 0.4 kg)"),
        std::string::npos)
        << e.what();
  }
}

TEST(IdentifyLogTest, AConstantOutputHasNothingToIdentify) {
  LogData log = NoisyTwoSegmentLog(300);
  log.y.topRows(300).setConstant(0.25);
  try {
    IdentifyLog(log, {});
    FAIL() << "expected an InputError";
  } catch (const InputError& e) {
    EXPECT_EQ(e.file(), "two.csv");
    EXPECT_EQ(e.field(), log.output_names[0]);
    EXPECT_NE(e.problem().find("is constant on t = [0, 2.99] s"), std::string::npos)
        << e.what();
  }
}

TEST(IdentifyLogTest, ValuesWhoseSquaresOverflowAreRefusedBeforeTheFit) {
  LogData log = NoisyTwoSegmentLog(300);
  log.y(10, 0) = 1e308;
  try {
    IdentifyLog(log, {});
    FAIL() << "expected an InputError";
  } catch (const InputError& e) {
    EXPECT_EQ(e.field(), log.output_names[0]);
    EXPECT_NE(e.problem().find("their squares overflow"), std::string::npos) << e.what();
  }
}

TEST(IdentifyLogTest, RejectsInvalidOptions) {
  const LogData log = NoisyTwoSegmentLog(300);
  IdentifyLogOptions o;
  o.validation_fraction = 0.95;
  EXPECT_THROW(IdentifyLog(log, o), std::invalid_argument);
  o = {};
  o.model = IdentifiedModelKind::kGreyBox;  // needs two outputs
  EXPECT_THROW(IdentifyLog(log, o), std::invalid_argument);
}

}  // namespace
}  // namespace ampc
