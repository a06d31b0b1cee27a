#include "ampc/identification/detrend.h"

#include <sstream>
#include <string>

#include <gtest/gtest.h>

#include "ampc/common/input_error.h"

namespace ampc {
namespace {

TEST(DetrendTest, RemovesEachSegmentsMeanAndKeepsThem) {
  std::istringstream csv(
      "t,v,h,g\n0,1,10,0.5\n1,3,12,0.5\n2,5,20,0.7\n3,7,22,0.7\n4,9,30,0.7\n");
  LogColumns c;
  c.inputs = {"v"};
  c.outputs = {"h"};
  c.schedule = "g";
  c.rho_offset = 0.0;
  LogData log = ParseLogCsv(csv, "tank.csv", c);
  const std::vector<SegmentMeans> means = RemoveSegmentMeans(&log, 1e-6);
  ASSERT_EQ(means.size(), 2u);
  EXPECT_EQ(means[0].end, 2);
  EXPECT_DOUBLE_EQ(means[0].u_mean(0), 2.0);
  EXPECT_DOUBLE_EQ(means[1].y_mean(0), 24.0);
  EXPECT_DOUBLE_EQ(log.u(0, 0), -1.0);
  EXPECT_DOUBLE_EQ(log.y(4, 0), 6.0);
  EXPECT_DOUBLE_EQ(OperatingPointAt(means, 0.7, 1e-6, true)(0), 7.0);
  EXPECT_EQ(OperatingPointAt(means, 0.9, 1e-6, true).size(), 0);
}

TEST(DetrendTest, ALogWithoutAScheduleColumnHasOneConstantRho) {
  std::istringstream csv("t,v1,v2,h1,h2\n0,1,2,3,4\n1,2,3,4,5\n2,3,4,5,6\n");
  LogColumns c;
  c.inputs = {"v1", "v2"};
  c.outputs = {"h1", "h2"};
  c.schedule = kNoSchedule;
  c.rho_offset = 0.0;
  const LogData log = ParseLogCsv(csv, "tank.csv", c);
  EXPECT_EQ(log.rho, Eigen::VectorXd::Zero(3));
  EXPECT_EQ(log.u(2, 1), 4.0);
  // A named column that is not there is an error naming the file and the column.
  std::istringstream again("t,v1,v2,h1,h2\n0,1,2,3,4\n1,2,3,4,5\n2,3,4,5,6\n");
  c.outputs = {"h1", "h3"};
  try {
    ParseLogCsv(again, "tank.csv", c);
    FAIL() << "no error";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("tank.csv"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("h3"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace ampc
