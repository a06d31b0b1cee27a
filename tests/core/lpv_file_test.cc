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
    p.discrete = DiscretizeZoh(p.continuous, f.ts);
    p.x_op = Eigen::Vector2d(0.1, -2.5e-7);
    p.u_op = Eigen::VectorXd::Zero(1);
    if (rho > 0.3) p.fit["nrmse"] = 0.0123;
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
    EXPECT_EQ(g.points[i].continuous.A, f.points[i].continuous.A);
    EXPECT_EQ(g.points[i].continuous.B, f.points[i].continuous.B);
    EXPECT_EQ(g.points[i].discrete.A, f.points[i].discrete.A);
    EXPECT_EQ(g.points[i].discrete.B, f.points[i].discrete.B);
    EXPECT_EQ(g.points[i].discrete.D, f.points[i].discrete.D);
    EXPECT_EQ(g.points[i].discrete.ts, 0.01);
    EXPECT_EQ(g.points[i].continuous.ts, 0.0);
    EXPECT_EQ(g.points[i].x_op, f.points[i].x_op);
    EXPECT_EQ(g.points[i].fit, f.points[i].fit);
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
  f.points[1].discrete.ts = 0.02;
  EXPECT_THROW(LpvFileToYaml(f), std::invalid_argument);
  f = Example();
  f.states = {"x"};
  EXPECT_THROW(LpvFileToYaml(f), std::invalid_argument);
  f = Example();
  f.points.clear();
  EXPECT_THROW(LpvFileToYaml(f), std::invalid_argument);
}

}  // namespace
}  // namespace ampc
