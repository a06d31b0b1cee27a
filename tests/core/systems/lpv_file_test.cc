#include "ampc/core/systems/lpv_file.h"

#include <fstream>
#include <sstream>
#include <string>

#include <gtest/gtest.h>

#include "ampc/common/input_error.h"
#include "ampc/core/systems/discretize.h"

namespace ampc {
namespace {

// A two-point grid of double integrators with a ρ-dependent gain, awkward numbers
// included (1/3, 1e-300) to test exact round trips.
LpvFile Example() {
  LpvFile f;
  f.parameter = "rho";
  f.ts = 0.01;
  f.source = "lpv_file_test \"example\"";
  f.states = {"x", "v"};
  f.inputs = {"u"};
  f.outputs = {"x"};
  for (double rho : {0.2, 0.4}) {
    Eigen::MatrixXd A(2, 2), B(2, 1), C(1, 2);
    A << 0, 1, -1.0 / 3.0, -1e-300;
    B << 0, 1.0 / rho;
    C << 1, 0;
    LpvFilePoint p;
    p.rho = rho;
    p.continuous = MakeStateSpace(A, B, C);
    p.discrete = DiscretizeZoh(*p.continuous, f.ts);
    p.x_op = Eigen::Vector2d(0.1, -2.5e-7);
    p.u_op = Eigen::VectorXd::Zero(1);
    if (rho > 0.3) {
      p.fit["nrmse"] = 0.0123;
      p.innovation_gain = Eigen::Vector2d(0.5, 1.0 / 7.0);
      p.note = "identified \"here\"";
    }
    f.points.push_back(p);
  }
  return f;
}

std::string FieldOf(const std::string& yaml) {
  try {
    ParseLpvFile(yaml, "m.yaml");
  } catch (const InputError& e) {
    EXPECT_EQ(e.file(), "m.yaml");
    return e.field();
  }
  return "<no error>";
}

TEST(LpvFileTest, RoundTripsExactly) {
  const LpvFile f = Example();
  const LpvFile g = ParseLpvFile(LpvFileToYaml(f));
  EXPECT_EQ(g.parameter, "rho");
  EXPECT_EQ(g.ts, 0.01);
  EXPECT_EQ(g.source, f.source);
  EXPECT_EQ(g.states, f.states);
  EXPECT_EQ(g.outputs, f.outputs);
  ASSERT_EQ(g.points.size(), 2u);
  for (size_t i = 0; i < 2; ++i) {
    EXPECT_EQ(g.points[i].rho, f.points[i].rho);
    EXPECT_EQ(g.points[i].continuous->A, f.points[i].continuous->A);
    EXPECT_EQ(g.points[i].continuous->B, f.points[i].continuous->B);
    EXPECT_EQ(g.points[i].discrete->A, f.points[i].discrete->A);
    EXPECT_EQ(g.points[i].discrete->B, f.points[i].discrete->B);
    EXPECT_EQ(g.points[i].discrete->D, f.points[i].discrete->D);
    EXPECT_EQ(g.points[i].discrete->ts, 0.01);
    EXPECT_EQ(g.points[i].continuous->ts, 0.0);
    EXPECT_EQ(g.points[i].x_op, f.points[i].x_op);
    EXPECT_EQ(g.points[i].fit, f.points[i].fit);
    EXPECT_EQ(g.points[i].innovation_gain, f.points[i].innovation_gain);
    EXPECT_EQ(g.points[i].note, f.points[i].note);
  }
  EXPECT_EQ(g.Discrete().grid(), (std::vector<double>{0.2, 0.4}));
  EXPECT_EQ(g.Discrete().ts(), 0.01);
  EXPECT_EQ(g.Continuous().At(0.3).B(1, 0), 0.5 * (5.0 + 2.5));
}

TEST(LpvFileTest, MatricesAreListsOfRows) {
  const std::string text = LpvFileToYaml(Example());
  EXPECT_NE(text.find("      C: [[1, 0]]"), std::string::npos) << text;
  EXPECT_NE(text.find("      B: [[0], [5]]"), std::string::npos) << text;
  EXPECT_NE(text.find("grid: [0.2, 0.4]"), std::string::npos);
  EXPECT_NE(text.find("parameter: \"rho\""), std::string::npos);
  std::ostringstream out;
  WriteLpvFile(out, Example());
  EXPECT_EQ(out.str(), text);
}

TEST(LpvFileTest, ReadErrorsNameTheField) {
  const std::string good = LpvFileToYaml(Example());
  const auto replace = [&good](const std::string& from, const std::string& to) {
    std::string s = good;
    const size_t at = s.find(from);
    EXPECT_NE(at, std::string::npos) << from;
    return s.replace(at, from.size(), to);
  };
  EXPECT_EQ(FieldOf(good), "<no error>");
  EXPECT_EQ(FieldOf(replace("ts: 0.01\n", "")), "ts");
  EXPECT_EQ(FieldOf(replace("ts: 0.01", "ts: fast")), "ts");
  EXPECT_EQ(FieldOf(replace("ts: 0.01", "ts: -1")), "ts");
  EXPECT_EQ(FieldOf(replace("      C: [[1, 0]]", "      C: [[1, 0, 3]]")),
            "points[0].continuous");
  EXPECT_EQ(FieldOf(replace("      A: [[0, 1], ", "      A: [[0, 1, 2], ")),
            "points[0].continuous.A[1]");
  EXPECT_EQ(FieldOf(replace("      B: [[0], [5]]", "      B: [[0], [x]]")),
            "points[0].continuous.B[1][0]");
  EXPECT_EQ(FieldOf(replace("grid: [0.2, 0.4]", "grid: [0.2, 0.5]")), "grid");
  EXPECT_EQ(FieldOf(replace("  - rho: 0.4", "  - rho: 0.1")), "points[1].rho");
  EXPECT_EQ(FieldOf(replace("    x_op: [0.1, -2.5e-07]", "    x_op: [0.1]")),
            "points[0].x_op");
  EXPECT_EQ(FieldOf(replace("format: ampc-lpv-model", "format: other")), "format");
  EXPECT_EQ(FieldOf("points: [1"), "");
  EXPECT_EQ(FieldOf("parameter: rho\nts: 0.01\npoints: []\n"), "points");
  try {
    ReadLpvFile("/nonexistent/m.yaml");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_EQ(e.file(), "/nonexistent/m.yaml");
  }
}

TEST(LpvFileTest, WriteRejectsInconsistentContent) {
  LpvFile f = Example();
  f.points[1].discrete->ts = 0.02;
  EXPECT_THROW(LpvFileToYaml(f), std::invalid_argument);
  f = Example();
  f.states = {"x"};
  EXPECT_THROW(LpvFileToYaml(f), std::invalid_argument);
  f = Example();
  f.points.clear();
  EXPECT_THROW(LpvFileToYaml(f), std::invalid_argument);
  f = Example();
  f.points[0].continuous.reset();
  f.points[0].discrete.reset();
  EXPECT_THROW(LpvFileToYaml(f), std::invalid_argument);
  f = Example();
  f.points[1].innovation_gain = Eigen::MatrixXd::Zero(1, 1);
  EXPECT_THROW(LpvFileToYaml(f), std::invalid_argument);
}

// An identified model is discrete (its continuous form may not exist); a design model
// may be continuous only. Either reads back as written, and the missing form is said.
TEST(LpvFileTest, PointsHoldEitherModelOrBoth) {
  LpvFile d = Example();
  for (LpvFilePoint& p : d.points) p.continuous.reset();
  const LpvFile dr = ParseLpvFile(LpvFileToYaml(d));
  EXPECT_TRUE(dr.HasDiscrete());
  EXPECT_FALSE(dr.HasContinuous());
  EXPECT_FALSE(dr.points[0].continuous.has_value());
  EXPECT_EQ(dr.Discrete().At(0.2).A, d.points[0].discrete->A);
  EXPECT_EQ(dr.nx(), 2);
  try {
    dr.Continuous();
    FAIL() << "no error for a file without continuous models";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("points[0]"), std::string::npos) << e.what();
  }
  LpvFile c = Example();
  for (LpvFilePoint& p : c.points) p.discrete.reset();
  const LpvFile cr = ParseLpvFile(LpvFileToYaml(c));
  EXPECT_TRUE(cr.HasContinuous());
  EXPECT_FALSE(cr.HasDiscrete());
  // The discrete models of a continuous-only file are its ZOH discretization at ts.
  EXPECT_EQ(cr.Discrete().At(0.4).A, Example().points[1].discrete->A);
  EXPECT_EQ(cr.Discrete().ts(), 0.01);
  // A point without either model is named.
  std::string text = LpvFileToYaml(c);
  const size_t at = text.find("    continuous:");
  ASSERT_NE(at, std::string::npos);
  text.erase(at, text.find("  - rho", at) - at);
  EXPECT_EQ(FieldOf(text), "points[0]");
}

TEST(LpvFileTest, VersionOneNeedsBothModelsAndLaterVersionsAreRefused) {
  std::string one = LpvFileToYaml(Example());
  one.replace(one.find("version: 2"), 10, "version: 1");
  EXPECT_EQ(FieldOf(one), "<no error>");
  LpvFile d = Example();
  for (LpvFilePoint& p : d.points) p.discrete.reset();
  std::string no_discrete = LpvFileToYaml(d);
  no_discrete.replace(no_discrete.find("version: 2"), 10, "version: 1");
  EXPECT_EQ(FieldOf(no_discrete), "points[0].discrete");
  std::string three = LpvFileToYaml(Example());
  three.replace(three.find("version: 2"), 10, "version: 3");
  EXPECT_EQ(FieldOf(three), "version");
}

// The file `ampc identify` wrote before the common format (scheduling map, nested fit
// records, continuous: null with the reason) still loads, its figures kept.
TEST(LpvFileTest, ReadsTheOldIdentifyFile) {
  const std::string old = R"(source: identified
log: run.csv
scheduling: {name: rho, unit: kg, column: payload, grid: [0.2, 0.4]}
ts: 0.01
inputs: [u]
outputs: [theta_cog]
structure: {kind: armax_observer_canonical, order: 1, predictor: innovation}
points:
  - rho: 0.2
    discrete: {A: [[1.05]], B: [[0.002]], C: [[1]], D: [[0]]}
    continuous: {A: [[4.879016416943]], B: [[0.19512]], C: [[1]], D: [[0]]}
    operating_point: {x: [0], u: [0]}
    fit:
      identified: true
      segments: 1
      samples: 9000
      parameters: 4
      K: [[0.9]]
      outputs:
        - {name: theta_cog, residual_rms: 0.001, fit_percent: 97.5, a: [-1.05]}
  - rho: 0.4
    discrete: {A: [[-0.5]], B: [[0.003]], C: [[1]], D: [[0]]}
    continuous: ~
    continuous_unavailable: A has the negative real eigenvalue -0.5
    operating_point: {x: [0], u: [0]}
    fit: {identified: false, note: interpolated}
)";
  const LpvFile f = ParseLpvFile(old, "old.yaml");
  EXPECT_EQ(f.parameter, "rho");
  EXPECT_EQ(f.ts, 0.01);
  ASSERT_EQ(f.points.size(), 2u);
  EXPECT_EQ(f.points[0].discrete->A(0, 0), 1.05);
  EXPECT_EQ(f.points[0].continuous->A(0, 0), 4.879016416943);
  EXPECT_EQ(f.points[0].fit.at("theta_cog.fit_percent"), 97.5);
  EXPECT_EQ(f.points[0].fit.at("samples"), 9000.0);
  EXPECT_EQ(f.points[0].innovation_gain(0, 0), 0.9);
  EXPECT_FALSE(f.points[1].continuous.has_value());
  EXPECT_NE(f.points[1].note.find("negative real"), std::string::npos);
  EXPECT_NE(f.points[1].note.find("interpolated"), std::string::npos);
  EXPECT_NE(f.source.find("run.csv"), std::string::npos);
  // It writes back in the common format.
  const LpvFile g = ParseLpvFile(LpvFileToYaml(f));
  EXPECT_EQ(g.points[1].discrete->A, f.points[1].discrete->A);
  // A broken old file names its field.
  std::string bad = old;
  bad.replace(bad.find("name: rho,"), 10, "nom: rho,");
  EXPECT_EQ(FieldOf(bad), "scheduling.name");
}

}  // namespace
}  // namespace ampc
