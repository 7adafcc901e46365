// Test-only nodelet: its callback on ~in throws what the message says (std::runtime_error for "throw ...",
// an int for "throw_unknown") and echoes anything else on ~out, behind the same CallbackGuard as every
// nodelet of the package, with the same diagnostics. The exception-boundary rostest loads it beside the
// pipeline: the manager and every nodelet in it must survive its exceptions.
#include <stdexcept>

#include <diagnostic_updater/diagnostic_updater.h>
#include <nodelet/nodelet.h>
#include <pluginlib/class_list_macros.hpp>
#include <ros/ros.h>
#include <std_msgs/String.h>

#include "trinocular_nbv/ros/callback_guard.h"

namespace trinocular_nbv_test
{

class ThrowingProbeNodelet : public nodelet::Nodelet
{
  void onInit() override
  {
    guard_ = std::make_unique<trinocular_nbv::CallbackGuard>(getName());
    ros::NodeHandle& nh = getNodeHandle();
    ros::NodeHandle& pnh = getPrivateNodeHandle();
    out_pub_ = pnh.advertise<std_msgs::String>("out", 10);
    updater_ = std::make_unique<diagnostic_updater::Updater>(nh, pnh, getName());
    updater_->setHardwareID("test");
    updater_->add("callbacks", guard_.get(), &trinocular_nbv::CallbackGuard::report);
    diagnostics_timer_ =
        nh.createWallTimer(ros::WallDuration(0.5), [this](const ros::WallTimerEvent&) { updater_->force_update(); });
    in_sub_ = pnh.subscribe<std_msgs::String>("in", 10, guard_->member("~in", &ThrowingProbeNodelet::onInput, this));
  }

  void onInput(const std_msgs::String::ConstPtr& msg)
  {
    if (msg->data == "throw_unknown")
      throw 42;
    if (msg->data.rfind("throw", 0) == 0)
      throw std::runtime_error(msg->data);
    out_pub_.publish(msg);
  }

  std::unique_ptr<trinocular_nbv::CallbackGuard> guard_;
  std::unique_ptr<diagnostic_updater::Updater> updater_;
  ros::WallTimer diagnostics_timer_;
  ros::Publisher out_pub_;
  ros::Subscriber in_sub_;
};

}  // namespace trinocular_nbv_test

PLUGINLIB_EXPORT_CLASS(trinocular_nbv_test::ThrowingProbeNodelet, nodelet::Nodelet)
