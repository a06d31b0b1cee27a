#include "ampc/identification/log_data.h"

#include <filesystem>
#include <fstream>
#include <sstream>
#include <stdexcept>

#include <gtest/gtest.h>

#include "ampc/common/input_error.h"

namespace ampc {
namespace {

LogData Parse(const std::string& text, const LogColumns& columns = {}) {
  std::istringstream in(text);
  return ParseLogCsv(in, "log.csv", columns);
}

// Expects ParseLogCsv to throw InputError naming log.csv, `field`, and containing `what`.
void ExpectInputError(const std::string& text, const std::string& field,
                      const std::string& what, const LogColumns& columns = {}) {
  try {
    Parse(text, columns);
    ADD_FAILURE() << "no InputError for field " << field;
  } catch (const InputError& e) {
    EXPECT_EQ(e.file(), "log.csv");
    EXPECT_EQ(e.field(), field) << e.what();
    EXPECT_NE(e.problem().find(what), std::string::npos) << e.what();
  }
}

TEST(LogDataTest, ReadsTheTraceColumnsAndIgnoresOthers) {
  const LogData log = Parse(
      "t,x,theta_cog,payload,u,qp_status\n"
      "0,0.1,0.01,0,1.5,solved\n"
      "0.01,0.2,0.02,0,-1.5,solved\n"
      "0.02,0.3,0.03,0.2,2.5,max_iterations\n"
      "\n");
  ASSERT_EQ(log.samples(), 3);
  EXPECT_DOUBLE_EQ(log.ts, 0.01);
  EXPECT_EQ(log.u.cols(), 1);
  EXPECT_EQ(log.y.cols(), 1);
  EXPECT_DOUBLE_EQ(log.u(1, 0), -1.5);
  EXPECT_DOUBLE_EQ(log.y(2, 0), 0.03);
  // ρ = m₃ + payload with m₃ = 0.2 kg.
  EXPECT_DOUBLE_EQ(log.rho(0), 0.2);
  EXPECT_DOUBLE_EQ(log.rho(2), 0.4);
  EXPECT_EQ(log.schedule_name, "payload");
}

TEST(LogDataTest, ColumnNamesAreOptions) {
  LogColumns c;
  c.inputs = {"tau"};
  c.outputs = {"theta_cog", "x"};
  c.schedule = "rho";
  c.rho_offset = 0.0;
  const LogData log = Parse(
      "t, rho, x, theta_cog, tau\n"
      "1.0, 0.3, 5, 6, 7\n"
      "1.5, 0.3, 8, 9, 10\n"
      "2.0, 0.3, 11, 12, 13\n",
      c);
  EXPECT_DOUBLE_EQ(log.ts, 0.5);
  EXPECT_DOUBLE_EQ(log.y(1, 0), 9.0);  // theta_cog first, as asked
  EXPECT_DOUBLE_EQ(log.y(1, 1), 8.0);  // then x
  EXPECT_DOUBLE_EQ(log.u(2, 0), 13.0);
  EXPECT_DOUBLE_EQ(log.rho(0), 0.3);
}

TEST(LogDataTest, BadFilesNameFileAndField) {
  const std::string ok_rows = "0,1,2,0\n0.01,1,2,0\n0.02,1,2,0\n";
  ExpectInputError("t,u,payload\n0,1,0\n0.01,1,0\n0.02,1,0\n", "theta_cog", "missing");
  ExpectInputError("t,u,theta_cog,payload\n0,1,2,0\n0.01,abc,2,0\n0.02,1,2,0\n", "u",
                   "row 2");
  ExpectInputError("t,u,theta_cog,payload\n0,1,2,0\n0.01,1,nan,0\n0.02,1,2,0\n",
                   "theta_cog", "not a finite number");
  ExpectInputError("t,u,theta_cog,payload\n0,1,2,0\n0.01,1,2\n0.02,1,2,0\n", "row 2",
                   "cells");
  ExpectInputError("t,u,theta_cog,payload\n0,1,2,0\n0.02,1,2,0\n0.01,1,2,0\n", "t",
                   "not strictly increasing at row 3");
  ExpectInputError(
      "t,u,theta_cog,payload\n0,1,2,0\n0.01,1,2,0\n0.02,1,2,0\n0.035,1,2,0\n", "t",
      "non-uniform sampling at row 4");
  ExpectInputError("t,u,theta_cog,payload\n0,1,2,0\n0.01,1,2,0\n", "", "at least 3");
  ExpectInputError("", "header", "empty");
  ExpectInputError("t,u,u,theta_cog,payload\n" + ok_rows, "u", "twice");
}

TEST(LogDataTest, SmallRoundingOfTimesIsAccepted) {
  // Times printed with 6 digits: steps differ by far less than the 0.1 % tolerance.
  const LogData log =
      Parse("t,u,theta_cog,payload\n0,1,2,0\n0.0100001,1,2,0\n0.02,1,2,0\n");
  EXPECT_NEAR(log.ts, 0.01, 1e-12);
}

TEST(LogDataTest, MissingFileIsAnInputError) {
  const std::string path =
      (std::filesystem::path(testing::TempDir()) / "no_such_log.csv").string();
  try {
    ReadLogCsv(path);
    ADD_FAILURE() << "no error";
  } catch (const InputError& e) {
    EXPECT_EQ(e.file(), path);
  }
}

TEST(LogDataTest, ReadsAFile) {
  const std::string path =
      (std::filesystem::path(testing::TempDir()) / "ampc_log_data_test.csv").string();
  {
    std::ofstream f(path);
    f << "t,u,theta_cog,payload\n0,1,2,0\n0.01,1,2,0.1\n0.02,1,2,0.1\n";
  }
  const LogData log = ReadLogCsv(path);
  EXPECT_EQ(log.file, path);
  EXPECT_DOUBLE_EQ(log.rho(2), 0.3);
  std::filesystem::remove(path);
}

TEST(LogDataTest, InvalidColumnsThrowInvalidArgument) {
  LogColumns c;
  c.outputs = {"u"};  // same as the input
  EXPECT_THROW(c.Validate(), std::invalid_argument);
  c = LogColumns{};
  c.inputs.clear();
  EXPECT_THROW(c.Validate(), std::invalid_argument);
  c = LogColumns{};
  c.sample_time_tolerance = 0.0;
  EXPECT_THROW(c.Validate(), std::invalid_argument);
}

}  // namespace
}  // namespace ampc
