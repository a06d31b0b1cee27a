#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "support/run_ampc.h"

#include "ampc/core/systems/lpv_file.h"

namespace {

constexpr auto RunAmpcCli = ampc::testing::RunAmpcExe;

std::vector<std::string> Lines(const std::string& path) {
  std::ifstream in(path);
  std::vector<std::string> lines;
  std::string line;
  while (std::getline(in, line)) lines.push_back(line);
  return lines;
}

std::vector<double> Fields(const std::string& line) {
  std::vector<double> v;
  std::stringstream ss(line);
  std::string item;
  while (std::getline(ss, item, ',')) v.push_back(std::strtod(item.c_str(), nullptr));
  return v;
}

std::string Temp(const std::string& name) { return ::testing::TempDir() + "/" + name; }

constexpr const char* kHeader =
    "t,x,theta0,theta1,theta2,theta3,x_dot,theta0_dot,theta1_dot,theta2_dot,theta3_dot,"
    "theta_cog,payload,u";

TEST(SimulateCliTest, WritesTheTraceCsv) {
  const std::string out = Temp("sim_full.csv");
  std::string log;
  ASSERT_EQ(
      RunAmpcCli("simulate --plant full --controller none --duration 0.5 --integrator "
                 "rk45 --out " +
                     out,
                 &log),
      0)
      << log;
  const std::vector<std::string> lines = Lines(out);
  ASSERT_EQ(lines.size(), 1u + 51u);  // Header, samples t = 0, 0.01, …, 0.5.
  EXPECT_EQ(lines[0], kHeader);
  const std::vector<double> first = Fields(lines[1]);
  ASSERT_EQ(first.size(), 14u);
  EXPECT_EQ(first[0], 0.0);
  EXPECT_NEAR(first[2], -10 * M_PI / 180, 1e-15);
  EXPECT_NEAR(first[11], -4.5178 * M_PI / 180, 1e-5);  // θ_cog of docs/plant.md.
  const std::vector<double> last = Fields(lines.back());
  EXPECT_NEAR(last[0], 0.5, 1e-12);
  EXPECT_LT(last[2], first[2] - 0.05);  // Falling backwards, open loop.
}

TEST(SimulateCliTest, RigidAndPendulumWriteLockedJointsAndTorque) {
  const std::string tf = Temp("torque.csv");
  {
    std::ofstream f(tf);
    f << "t,u\n0,1\n0.05,-40\n";
  }
  for (const char* plant : {"rigid", "pendulum"}) {
    const std::string out = Temp(std::string("sim_") + plant + ".csv");
    std::string log;
    ASSERT_EQ(
        RunAmpcCli(std::string("simulate --plant ") + plant + " --torque-file " + tf +
                       " --duration 0.1 --payload 0.2 --initial 0,5,5,5 --quiet --out " +
                       out,
                   &log),
        0)
        << log;
    const std::vector<std::string> lines = Lines(out);
    ASSERT_EQ(lines.size(), 12u);
    const std::vector<double> r2 = Fields(lines[3]), r8 = Fields(lines[8]);
    EXPECT_EQ(r2[13], 1.0);
    EXPECT_EQ(r8[13], -15.0);  // Saturated at τ_max.
    EXPECT_EQ(r8[12], 0.2);
    EXPECT_NEAR(r8[3], 5 * M_PI / 180, 1e-15);  // Locked arm at its posture.
    EXPECT_EQ(r8[8], 0.0);
  }
}

TEST(SimulateCliTest, StopsWhenFallen) {
  const std::string out = Temp("sim_fall.csv");
  std::string log;
  ASSERT_EQ(RunAmpcCli("simulate --plant pendulum --duration 5 --out " + out, &log), 0)
      << log;
  EXPECT_NE(log.find("fell"), std::string::npos) << log;
  const std::vector<std::string> lines = Lines(out);
  ASSERT_GT(lines.size(), 10u);
  EXPECT_LT(lines.size(), 502u);
  EXPECT_GT(std::abs(Fields(lines.back())[11]), M_PI / 3);
}

TEST(SimulateCliTest, ClosedLoopWritesTheClosedLoopColumns) {
  const std::string out = Temp("closed.csv");
  std::string log;
  ASSERT_EQ(RunAmpcCli("simulate --plant full --controller ampc_lqg --duration 2 --quiet "
                       "--out " +
                           out,
                       &log),
            0)
      << log;
  const std::vector<std::string> lines = Lines(out);
  ASSERT_EQ(lines.size(), 201u);  // header + 200 samples
  EXPECT_NE(lines[0].find(",u,x_ref,theta_ref,x_meas,theta_meas,qp_status"),
            std::string::npos)
      << lines[0];
  // Still balancing after 2 s: |θ_cog| small.
  EXPECT_LT(std::abs(Fields(lines.back())[11]), 0.2);
}

// The closed loop takes the plant of --params (here three links) and the arm set points
// of --initial, as the open loop does.
TEST(SimulateCliTest, ClosedLoopRunsOnTheParamsPlant) {
  const std::string params = Temp("three_links.yaml");
  {
    std::ofstream f(params);
    f << "link_masses: [1.5, 0.7, 0.3]\nlink_lengths: [0.2, 0.2, 0.15]\n"
         "servo_kp: [140, 30]\nservo_kd: [7, 1.5]\narm_setpoint_deg: [10, 5]\n";
  }
  const std::string out = Temp("three_links.csv");
  std::string log;
  ASSERT_EQ(RunAmpcCli("simulate --plant full --controller lqg_lqg --duration 2 --quiet "
                       "--params " +
                           params + " --initial -5,10,5 --integrator rk45 --out " + out,
                       &log),
            0)
      << log;
  const std::vector<std::string> lines = Lines(out);
  ASSERT_EQ(lines.size(), 201u);
  EXPECT_EQ(lines[0].rfind("t,x,theta0,theta1,theta2,x_dot,", 0), 0u) << lines[0];
  EXPECT_EQ(RunAmpcCli("simulate --plant full --controller lqg_lqg --params " + params +
                           " --initial -5,10,5,5 --out " + out,
                       &log),
            2);
  EXPECT_NE(log.find("--initial"), std::string::npos) << log;
}

TEST(SimulateCliTest, BadInputExitsTwoNamingTheField) {
  const std::string out = Temp("bad.csv");
  std::string log;
  EXPECT_EQ(RunAmpcCli("simulate --plant full --controller lqr --out " + out, &log), 2);
  EXPECT_NE(log.find("--controller"), std::string::npos) << log;
  EXPECT_NE(log.find("unknown controller"), std::string::npos) << log;
  EXPECT_EQ(
      RunAmpcCli("simulate --plant pendulum --controller lqg_lqg --out " + out, &log), 2);
  EXPECT_NE(log.find("--plant"), std::string::npos) << log;
  EXPECT_EQ(RunAmpcCli("simulate --plant cart --out " + out, &log), 2);
  EXPECT_NE(log.find("--plant"), std::string::npos) << log;
  EXPECT_EQ(RunAmpcCli("simulate --plant full --duration -1 --out " + out, &log), 2);
  EXPECT_NE(log.find("--duration"), std::string::npos) << log;
  EXPECT_EQ(RunAmpcCli("simulate --plant full --initial 1,2,x,4 --out " + out, &log), 2);
  EXPECT_NE(log.find("--initial"), std::string::npos) << log;
  EXPECT_EQ(RunAmpcCli("simulate --plant full --initial 1,2 --out " + out, &log), 2);
  EXPECT_EQ(RunAmpcCli("simulate --plant full --payload -0.1 --out " + out, &log), 2);
  EXPECT_NE(log.find("--payload"), std::string::npos) << log;
  EXPECT_EQ(RunAmpcCli("simulate --plant full --dt 0.1 --out " + out, &log), 2);
  EXPECT_NE(log.find("--dt"), std::string::npos) << log;
  EXPECT_EQ(
      RunAmpcCli("simulate --plant full --torque 1 --torque-file x.csv --out " + out,
                 &log),
      2);
  const std::string params = Temp("bad_params.yaml");
  {
    std::ofstream f(params);
    f << "link_masses: [1.5, -0.7, 0.4, 0.2]\n";
  }
  EXPECT_EQ(
      RunAmpcCli("simulate --plant full --params " + params + " --out " + out, &log), 2);
  EXPECT_NE(log.find("link_masses[1]"), std::string::npos) << log;
  EXPECT_NE(log.find(params), std::string::npos) << log;
  const std::string tf = Temp("bad_torque.csv");
  {
    std::ofstream f(tf);
    f << "t,u\n0,1\n0.5,oops\n";
  }
  EXPECT_EQ(
      RunAmpcCli("simulate --plant full --torque-file " + tf + " --out " + out, &log), 2);
  EXPECT_NE(log.find("line 3"), std::string::npos) << log;
  std::ifstream missing(out);
  EXPECT_FALSE(missing.good());  // Nothing was written by the failed runs.
}

TEST(LinearizeCliTest, WritesTheLpvModelFile) {
  const std::string out = Temp("lpv_full.yaml");
  std::string log;
  ASSERT_EQ(RunAmpcCli("linearize --plant full --rho 0.2,0.3,0.4 --out " + out, &log), 0)
      << log;
  const ampc::LpvFile f = ampc::ReadLpvFile(out);
  ASSERT_EQ(f.points.size(), 3u);
  EXPECT_EQ(f.parameter, "rho");
  EXPECT_EQ(f.ts, 0.01);
  EXPECT_EQ(f.points[1].rho, 0.3);
  EXPECT_EQ(f.points[0].continuous->nx(), 10);
  EXPECT_EQ(f.points[0].discrete->ny(), 2);
  EXPECT_EQ(f.states[1], "theta0");
  EXPECT_EQ(RunAmpcCli("linearize --plant pendulum --rho 0.1 --out " + out, &log), 2);
  EXPECT_NE(log.find("--rho"), std::string::npos) << log;
  EXPECT_EQ(RunAmpcCli("linearize --plant rigid --rho 0.4,0.2 --out " + out, &log), 2);
}

}  // namespace
