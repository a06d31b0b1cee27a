// The robot's cascades through the any-plant interface (cascade_system_adapter.h): the
// same torques as the cascade called directly, ρ from the scheduling values, and an
// error naming the plant on any other plant.

#include <gtest/gtest.h>

#include <memory>
#include <string>

#include "ampc/common/input_error.h"
#include "ampc/studies/controllers/cascade_system_adapter.h"
#include "ampc/studies/controllers/registry.h"
#include "support/test_plants_system.h"

namespace ampc {
namespace {

TEST(CascadeSystemAdapterTest, RunsTheCascadeOnTheRobotRow) {
  const SystemContext c = test::ContextOf(GetPlant("robot", "", "plant"), 0.01);
  const Plant& plant = *c.plant;
  const int ix = plant.OutputIndex("x"), ith = plant.OutputIndex("theta_cog");
  ASSERT_GE(ix, 0);
  ASSERT_GE(ith, 0);
  const int ip = plant.ParameterIndex("payload"),
            il = plant.ParameterIndex("last_link_mass");
  for (const char* name : {"pid_pid", "lqg_lqg", "ampc_lqg", "mpc_lqg"}) {
    SCOPED_TRACE(name);
    const ControllerSettings s = DefaultSettings(name);
    std::unique_ptr<SystemController> wrapped = s.BuildSystem(c);
    EXPECT_EQ(wrapped->name(), name);
    std::unique_ptr<CascadeController> direct = s.Build(RobotControllerContext(c));
    Eigen::VectorXd sched(static_cast<Eigen::Index>(c.scheduling_names.size()));
    for (std::size_t i = 0; i < c.scheduling_names.size(); ++i) {
      sched(static_cast<Eigen::Index>(i)) =
          c.parameters(plant.ParameterIndex(c.scheduling_names[i]));
    }
    const double rho = c.parameters(ip) + c.parameters(il);
    for (int k = 0; k < 50; ++k) {
      const double t = 0.01 * k;
      Eigen::VectorXd y = Eigen::VectorXd::Zero(plant.ny());
      y(ix) = 0.001 * k;
      y(ith) = 0.02 * std::cos(0.3 * k);
      Eigen::VectorXd r = Eigen::VectorXd::Zero(plant.ny());
      r(ix) = 0.1;
      const double u = wrapped->Step(t, y, r, sched).u(0);
      CascadeMeasurement m;
      m.t = t;
      m.x_ref = 0.1;
      m.x = y(ix);
      m.theta = y(ith);
      m.rho = rho;
      EXPECT_EQ(u, direct->Step(m).torque) << k;
    }
  }
}

TEST(CascadeSystemAdapterTest, OtherPlantsAreAnInputErrorNamingThePlant) {
  const SystemContext c = test::ContextOf(test::TestCartPole(), 0.01);
  try {
    DefaultSettings("lqg_lqg").BuildSystem(c);
    FAIL() << "no error";
  } catch (const InputError& e) {
    EXPECT_EQ(e.field(), "plant");
    EXPECT_NE(std::string(e.what()).find("robot"), std::string::npos);
  }
}

}  // namespace
}  // namespace ampc
