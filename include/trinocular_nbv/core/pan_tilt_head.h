#pragma once

namespace trinocular_nbv
{

/// @brief Joint limits and speed of one head axis.
struct JointLimits
{
  double min_rad = 0.0;            ///< lower position limit [rad]
  double max_rad = 0.0;            ///< upper position limit [rad]
  double max_speed_rad_s = 1.0;    ///< speed limit [rad/s]
};

/// @brief A pan-tilt head that moves each joint toward its commanded position at its speed limit.
class PanTiltHead
{
public:
  /**
   * @brief Starts at rest at 0 (clamped into the limits).
   * @throws std::invalid_argument when min > max, a limit is not finite or a speed is not positive
   */
  PanTiltHead(const JointLimits& pan, const JointLimits& tilt);

  /// @brief Sets a new pan goal [rad], clamped to the limits; a NaN is ignored.
  /// @return false when the command was clamped or ignored
  bool commandPan(double pan_rad);
  /// @brief Sets a new tilt goal [rad], clamped to the limits; a NaN is ignored.
  /// @return false when the command was clamped or ignored
  bool commandTilt(double tilt_rad);
  /// @brief Advances the joints by dt_s [s] toward their goals at their speed limits.
  /// @throws std::invalid_argument when dt_s is negative or not finite
  void step(double dt_s);

  double pan() const { return pan_rad_; }        ///< current pan [rad]
  double tilt() const { return tilt_rad_; }      ///< current tilt [rad]
  double panVelocity() const { return pan_velocity_rad_s_; }    ///< [rad/s] during the last step
  double tiltVelocity() const { return tilt_velocity_rad_s_; }  ///< [rad/s] during the last step
  /// @brief True when both joints stand exactly at their goals.
  bool atGoal() const;
  const JointLimits& panLimits() const { return pan_limits_; }    ///< pan limits as constructed
  const JointLimits& tiltLimits() const { return tilt_limits_; }  ///< tilt limits as constructed

private:
  JointLimits pan_limits_, tilt_limits_;
  double pan_rad_ = 0.0, tilt_rad_ = 0.0;
  double pan_goal_rad_ = 0.0, tilt_goal_rad_ = 0.0;
  double pan_velocity_rad_s_ = 0.0, tilt_velocity_rad_s_ = 0.0;
};

}  // namespace trinocular_nbv
