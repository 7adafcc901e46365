#include "trinocular_nbv/ros/callback_guard.h"

#include <diagnostic_msgs/DiagnosticStatus.h>
#include <ros/console.h>

namespace trinocular_nbv
{

namespace
{
constexpr double kLogPeriodS = 5.0;
}  // namespace

void CallbackGuard::caught(const char* callback, const std::string& what)
{
  std::lock_guard<std::mutex> lock(mutex_);
  ++caught_;
  const std::uint64_t count = ++by_callback_[callback];
  last_ = std::string(callback) + ": " + what;
  const ros::WallTime now = ros::WallTime::now();
  auto logged = last_logged_.find(callback);
  if (logged == last_logged_.end() || (now - logged->second).toSec() >= kLogPeriodS)
  {
    last_logged_[callback] = now;
    // One call site serves every nodelet, so the nodelet's name goes into the text, not the logger name.
    ROS_ERROR_STREAM(nodelet_name_ << ": exception in callback " << callback << " caught, its input dropped (" << count
                                  << " so far): " << what);
  }
}

void CallbackGuard::report(diagnostic_updater::DiagnosticStatusWrapper& status)
{
  std::lock_guard<std::mutex> lock(mutex_);
  if (caught_ > caught_at_report_)
    status.summary(diagnostic_msgs::DiagnosticStatus::ERROR, "exception in callback " + last_);
  else
    status.summary(diagnostic_msgs::DiagnosticStatus::OK, "no exception in callbacks since the last report");
  status.add("callback exceptions", caught_);
  for (const auto& [callback, count] : by_callback_)
    status.add("exceptions: " + callback, count);
  if (!last_.empty())
    status.add("last callback exception", last_);
  caught_at_report_ = caught_;
}

std::uint64_t CallbackGuard::count() const
{
  std::lock_guard<std::mutex> lock(mutex_);
  return caught_;
}

}  // namespace trinocular_nbv
