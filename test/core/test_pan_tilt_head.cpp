#include <cmath>
#include <limits>
#include <stdexcept>
#include <vector>

#include <gtest/gtest.h>

#include "trinocular_nbv/core/pan_tilt_head.h"

namespace trinocular_nbv
{
namespace
{

// The limits of urdf/trinocular_robot.urdf.
PanTiltHead urdfHead()
{
  return PanTiltHead(JointLimits{ -2.7, 2.7, 1.5 }, JointLimits{ -0.6, 0.6, 1.0 });
}

TEST(PanTiltHead, StartsAtRestAtZero)
{
  const PanTiltHead head = urdfHead();
  EXPECT_EQ(head.pan(), 0.0);
  EXPECT_EQ(head.tilt(), 0.0);
  EXPECT_TRUE(head.atGoal());
  const PanTiltHead offset(JointLimits{ 0.5, 1.0, 1.0 }, JointLimits{ -1.0, -0.2, 1.0 });
  EXPECT_EQ(offset.pan(), 0.5);
  EXPECT_EQ(offset.tilt(), -0.2);
}

TEST(PanTiltHead, LimitsClampCommands)
{
  struct Case
  {
    double pan_command, tilt_command;
    double pan_goal, tilt_goal;
    bool pan_accepted, tilt_accepted;
  };
  const std::vector<Case> table = {
    { 1.0, 0.3, 1.0, 0.3, true, true },      { 3.0, 0.7, 2.7, 0.6, false, false },
    { -3.0, -0.9, -2.7, -0.6, false, false }, { 2.7, -0.6, 2.7, -0.6, true, true },
  };
  for (const Case& c : table)
  {
    PanTiltHead head = urdfHead();
    EXPECT_EQ(head.commandPan(c.pan_command), c.pan_accepted);
    EXPECT_EQ(head.commandTilt(c.tilt_command), c.tilt_accepted);
    for (int i = 0; i < 1000 && !head.atGoal(); ++i)
    {
      head.step(0.01);
    }
    EXPECT_TRUE(head.atGoal());
    EXPECT_DOUBLE_EQ(head.pan(), c.pan_goal);
    EXPECT_DOUBLE_EQ(head.tilt(), c.tilt_goal);
  }
}

TEST(PanTiltHead, NanCommandIsIgnored)
{
  PanTiltHead head = urdfHead();
  EXPECT_FALSE(head.commandPan(std::numeric_limits<double>::quiet_NaN()));
  EXPECT_FALSE(head.commandTilt(std::numeric_limits<double>::quiet_NaN()));
  head.step(0.1);
  EXPECT_EQ(head.pan(), 0.0);
  EXPECT_TRUE(head.atGoal());
}

TEST(PanTiltHead, SpeedLimitRespectedOverSteps)
{
  PanTiltHead head = urdfHead();
  head.commandPan(-2.0);
  head.commandTilt(0.5);
  const double dt_s = 0.05;
  int steps = 0;
  double previous_pan = head.pan(), previous_tilt = head.tilt();
  while (!head.atGoal())
  {
    ASSERT_LT(++steps, 1000);
    head.step(dt_s);
    EXPECT_LE(std::abs(head.pan() - previous_pan), 1.5 * dt_s + 1e-12);
    EXPECT_LE(std::abs(head.tilt() - previous_tilt), 1.0 * dt_s + 1e-12);
    EXPECT_LE(std::abs(head.panVelocity()), 1.5 + 1e-9);
    EXPECT_LE(std::abs(head.tiltVelocity()), 1.0 + 1e-9);
    EXPECT_NEAR(head.panVelocity(), (head.pan() - previous_pan) / dt_s, 1e-9);
    previous_pan = head.pan();
    previous_tilt = head.tilt();
  }
  // 2.0 rad at 1.5 rad/s takes 1.33 s: 27 steps of 0.05 s, the last one partial.
  EXPECT_EQ(steps, 27);
  EXPECT_EQ(head.pan(), -2.0);
  EXPECT_EQ(head.tilt(), 0.5);
  head.step(dt_s);
  EXPECT_EQ(head.panVelocity(), 0.0);
  EXPECT_EQ(head.tiltVelocity(), 0.0);
}

TEST(PanTiltHead, FullSpeedUntilCloseToGoal)
{
  PanTiltHead head = urdfHead();
  head.commandPan(1.0);
  head.step(0.1);
  EXPECT_NEAR(head.pan(), 0.15, 1e-12);
  EXPECT_NEAR(head.panVelocity(), 1.5, 1e-12);
  EXPECT_FALSE(head.atGoal());
  head.commandPan(0.0);  // a new goal reverses the motion
  head.step(0.1);
  EXPECT_NEAR(head.pan(), 0.0, 1e-12);
  EXPECT_NEAR(head.panVelocity(), -1.5, 1e-12);
  EXPECT_TRUE(head.atGoal());
}

TEST(PanTiltHead, InvalidArgumentsThrow)
{
  EXPECT_THROW(PanTiltHead(JointLimits{ 1.0, -1.0, 1.0 }, JointLimits{ -1.0, 1.0, 1.0 }), std::invalid_argument);
  EXPECT_THROW(PanTiltHead(JointLimits{ -1.0, 1.0, 0.0 }, JointLimits{ -1.0, 1.0, 1.0 }), std::invalid_argument);
  EXPECT_THROW(PanTiltHead(JointLimits{ -1.0, 1.0, 1.0 }, JointLimits{ -1.0, 1.0, -2.0 }), std::invalid_argument);
  PanTiltHead head = urdfHead();
  EXPECT_THROW(head.step(-0.1), std::invalid_argument);
}

}  // namespace
}  // namespace trinocular_nbv
