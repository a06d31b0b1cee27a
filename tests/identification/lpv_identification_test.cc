#include "ampc/identification/lpv_identification.h"

#include <random>
#include <sstream>
#include <stdexcept>

#include <gtest/gtest.h>
#include <yaml-cpp/yaml.h>

#include "ampc/common/input_error.h"
#include "support/sim_util.h"

namespace ampc {
namespace {

using testing_util::GaussianMatrix;

StateSpace Plant(double a1, double a2, double b1, double b2) {
  Eigen::VectorXd a(2), b(2);
  a << a1, a2;
  b << b1, b2;
  return ObserverCanonicalModel(a, b, 0.01);
}

// A log of two segments, ρ = 0.2 kg (payload 0) then 0.4 kg (payload 0.2), from two
// known stable models; the state carries over the step, as in the plant.
LogData TwoSegmentLog(const StateSpace& first, const StateSpace& second, int n1, int n2) {
  std::mt19937 rng(4);
  const int n = n1 + n2;
  LogData log;
  log.file = "two.csv";
  log.ts = 0.01;
  log.t = Eigen::VectorXd::LinSpaced(n, 0.0, 0.01 * (n - 1));
  log.u = GaussianMatrix(n, 1, 1.0, &rng);
  log.y.resize(n, 1);
  log.rho.resize(n);
  log.input_names = {"u"};
  log.output_names = {"theta_cog"};
  log.schedule_name = "payload";
  Eigen::VectorXd x = Eigen::VectorXd::Zero(2);
  for (int k = 0; k < n; ++k) {
    const StateSpace& m = k < n1 ? first : second;
    log.rho(k) = k < n1 ? 0.2 : 0.4;
    log.y(k, 0) = (m.C * x)(0);
    x = m.A * x + m.B * log.u(k, 0);
  }
  return log;
}

TEST(SplitByScheduleTest, FindsTheRuns) {
  Eigen::VectorXd rho(7);
  rho << 0.2, 0.2, 0.2, 0.4, 0.4, 0.2, 0.2;
  const std::vector<ScheduleSegment> s = SplitBySchedule(rho, 1e-9);
  ASSERT_EQ(s.size(), 3u);
  EXPECT_EQ(s[0].begin, 0);
  EXPECT_EQ(s[0].end, 3);
  EXPECT_EQ(s[1].begin, 3);
  EXPECT_EQ(s[1].end, 5);
  EXPECT_DOUBLE_EQ(s[1].rho, 0.4);
  EXPECT_EQ(s[2].samples(), 2);
  EXPECT_THROW(SplitBySchedule(rho, -1.0), std::invalid_argument);
}

TEST(LpvIdentificationTest, TwoSegmentLogGivesATwoPointGrid) {
  const StateSpace light = Plant(-1.8, 0.85, 0.5, 0.3);
  const StateSpace heavy = Plant(-1.7, 0.80, 0.4, 0.2);
  const LogData log = TwoSegmentLog(light, heavy, 300, 300);
  const LpvIdentificationResult r = IdentifyLpvModel(log);
  ASSERT_EQ(r.model.grid().size(), 2u);
  EXPECT_DOUBLE_EQ(r.model.grid()[0], 0.2);
  EXPECT_DOUBLE_EQ(r.model.grid()[1], 0.4);
  EXPECT_DOUBLE_EQ(r.model.ts(), 0.01);
  ASSERT_EQ(r.points.size(), 2u);
  EXPECT_EQ(r.segments.size(), 2u);
  // Noise-free: both local models exactly, the heavy one from a non-zero initial state.
  EXPECT_LT((r.model.At(0.2).A - light.A).norm(), 1e-7);
  EXPECT_LT((r.model.At(0.2).B - light.B).norm(), 1e-7);
  EXPECT_LT((r.model.At(0.4).A - heavy.A).norm(), 1e-7);
  EXPECT_LT((r.model.At(0.4).B - heavy.B).norm(), 1e-7);
  for (const IdentifiedPoint& p : r.points) {
    ASSERT_TRUE(p.fit.has_value());
    EXPECT_GT(p.fit->outputs[0].fit_percent, 99.999);
    EXPECT_TRUE(p.continuous.ok) << p.continuous.reason;
  }
}

TEST(LpvIdentificationTest, RequestedGridInterpolatesBetweenIdentifiedPoints) {
  const StateSpace light = Plant(-1.8, 0.85, 0.5, 0.3);
  const StateSpace heavy = Plant(-1.7, 0.80, 0.4, 0.2);
  const LogData log = TwoSegmentLog(light, heavy, 300, 300);
  LpvIdentificationSettings s;
  s.rho_grid = {0.4, 0.2, 0.3};  // unsorted on purpose
  const LpvIdentificationResult r = IdentifyLpvModel(log, s);
  ASSERT_EQ(r.points.size(), 3u);
  EXPECT_DOUBLE_EQ(r.points[1].rho, 0.3);
  EXPECT_FALSE(r.points[1].fit.has_value());
  EXPECT_TRUE(r.points[0].fit.has_value());
  // Observer canonical form: the midpoint's coefficients are the mean ones.
  const StateSpace mid = Plant(-1.75, 0.825, 0.45, 0.25);
  EXPECT_LT((r.points[1].discrete.A - mid.A).norm(), 1e-7);
  EXPECT_LT((r.points[1].discrete.B - mid.B).norm(), 1e-7);

  s.rho_grid = {0.2, 0.5};
  try {
    IdentifyLpvModel(log, s);
    ADD_FAILURE() << "no error for a grid value outside the log";
  } catch (const InputError& e) {
    EXPECT_EQ(e.file(), "two.csv");
    EXPECT_NE(e.problem().find("outside"), std::string::npos) << e.what();
  }
}

TEST(LpvIdentificationTest, ShortSegmentsAreSkippedAndNoneLeftIsAnError) {
  const StateSpace light = Plant(-1.8, 0.85, 0.5, 0.3);
  const StateSpace heavy = Plant(-1.7, 0.80, 0.4, 0.2);
  const LogData log = TwoSegmentLog(light, heavy, 300, 20);
  const LpvIdentificationResult r = IdentifyLpvModel(log);
  ASSERT_EQ(r.points.size(), 1u);
  EXPECT_DOUBLE_EQ(r.points[0].rho, 0.2);
  EXPECT_FALSE(r.segments[1].used);
  LpvIdentificationSettings s;
  s.min_segment_samples = 400;
  EXPECT_THROW(IdentifyLpvModel(log, s), InputError);
  s.min_segment_samples = 3;  // below 2·order + 1
  EXPECT_THROW(IdentifyLpvModel(log, s), std::invalid_argument);
}

TEST(IdentifiedLpvFileTest, IsTheCommonLpvFileWithTheFitFigures) {
  const LogData log =
      TwoSegmentLog(Plant(-1.8, 0.85, 0.5, 0.3), Plant(-1.7, 0.80, 0.4, 0.2), 300, 300);
  LpvIdentificationSettings s;
  s.rho_grid = {0.2, 0.3, 0.4};
  const LpvIdentificationResult r = IdentifyLpvModel(log, s);
  const std::string text = LpvFileToYaml(IdentifiedLpvFile(r, log));
  const LpvFile f = ParseLpvFile(text, "identified.yaml");
  EXPECT_EQ(f.parameter, "rho");
  EXPECT_EQ(f.ts, log.ts);
  ASSERT_EQ(f.points.size(), 3u);
  EXPECT_EQ(f.outputs, std::vector<std::string>{"theta_cog"});
  const LpvFilePoint& p0 = f.points[0];
  EXPECT_DOUBLE_EQ(p0.rho, 0.2);
  ASSERT_TRUE(p0.discrete.has_value());
  EXPECT_EQ(p0.discrete->A, r.points[0].discrete.A);  // exact digits
  EXPECT_EQ(p0.innovation_gain, r.points[0].fit->K);
  ASSERT_TRUE(p0.continuous.has_value());
  EXPECT_GT(p0.fit.at("theta_cog.fit_percent"), 99.9);
  EXPECT_EQ(p0.fit.at("samples"), 300.0);
  EXPECT_TRUE(f.points[1].fit.empty());
  EXPECT_NE(f.points[1].note.find("interpolated"), std::string::npos);
  EXPECT_EQ(f.Discrete().At(0.3).A, r.model.At(0.3).A);
}

}  // namespace
}  // namespace ampc
