#include "trinocular_nbv/core/pan_tilt_head.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace trinocular_nbv
{
namespace
{

void validate(const JointLimits& limits, const std::string& axis)
{
  if (!std::isfinite(limits.min_rad) || !std::isfinite(limits.max_rad) || limits.min_rad > limits.max_rad)
  {
    throw std::invalid_argument("PanTiltHead: " + axis + " limits must be finite with min <= max");
  }
  if (!std::isfinite(limits.max_speed_rad_s) || !(limits.max_speed_rad_s > 0.0))
  {
    throw std::invalid_argument("PanTiltHead: " + axis + " speed limit must be positive");
  }
}

// Moves `position` toward `goal` by at most `max_step`; returns the distance moved (signed).
double advance(double* position, double goal, double max_step)
{
  const double delta = std::clamp(goal - *position, -max_step, max_step);
  // Land exactly on the goal so that atGoal() needs no tolerance.
  *position = std::abs(goal - *position) <= max_step ? goal : *position + delta;
  return delta;
}

}  // namespace

PanTiltHead::PanTiltHead(const JointLimits& pan, const JointLimits& tilt) : pan_limits_(pan), tilt_limits_(tilt)
{
  validate(pan, "pan");
  validate(tilt, "tilt");
  pan_rad_ = pan_goal_rad_ = std::clamp(0.0, pan.min_rad, pan.max_rad);
  tilt_rad_ = tilt_goal_rad_ = std::clamp(0.0, tilt.min_rad, tilt.max_rad);
}

bool PanTiltHead::commandPan(double pan_rad)
{
  if (std::isnan(pan_rad))
  {
    return false;
  }
  pan_goal_rad_ = std::clamp(pan_rad, pan_limits_.min_rad, pan_limits_.max_rad);
  return pan_goal_rad_ == pan_rad;
}

bool PanTiltHead::commandTilt(double tilt_rad)
{
  if (std::isnan(tilt_rad))
  {
    return false;
  }
  tilt_goal_rad_ = std::clamp(tilt_rad, tilt_limits_.min_rad, tilt_limits_.max_rad);
  return tilt_goal_rad_ == tilt_rad;
}

void PanTiltHead::step(double dt_s)
{
  if (!std::isfinite(dt_s) || dt_s < 0.0)
  {
    throw std::invalid_argument("PanTiltHead::step: dt_s must be finite and non-negative");
  }
  if (dt_s == 0.0)
  {
    pan_velocity_rad_s_ = tilt_velocity_rad_s_ = 0.0;
    return;
  }
  pan_velocity_rad_s_ = advance(&pan_rad_, pan_goal_rad_, pan_limits_.max_speed_rad_s * dt_s) / dt_s;
  tilt_velocity_rad_s_ = advance(&tilt_rad_, tilt_goal_rad_, tilt_limits_.max_speed_rad_s * dt_s) / dt_s;
}

bool PanTiltHead::atGoal() const
{
  return pan_rad_ == pan_goal_rad_ && tilt_rad_ == tilt_goal_rad_;
}

}  // namespace trinocular_nbv
