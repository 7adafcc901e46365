#include "trinocular_nbv/ros/input_health.h"

#include <diagnostic_msgs/DiagnosticStatus.h>

namespace trinocular_nbv
{

void InputHealth::drop(const std::string& reason)
{
  std::lock_guard<std::mutex> lock(mutex_);
  ++dropped_;
  ++drops_by_reason_[reason.substr(0, reason.find(':'))];
  last_reason_ = reason;
}

void InputHealth::accept()
{
  std::lock_guard<std::mutex> lock(mutex_);
  ++accepted_;
}

void InputHealth::report(diagnostic_updater::DiagnosticStatusWrapper* status)
{
  std::lock_guard<std::mutex> lock(mutex_);
  const std::uint64_t new_drops = dropped_ - dropped_at_report_;
  const std::uint64_t new_accepts = accepted_ - accepted_at_report_;
  if (new_drops > 0)
    status->mergeSummary(new_accepts == 0 ? diagnostic_msgs::DiagnosticStatus::ERROR
                                          : diagnostic_msgs::DiagnosticStatus::WARN,
                         "dropped input: " + last_reason_);
  status->add("accepted inputs", accepted_);
  status->add("dropped inputs", dropped_);
  for (const auto& [reason, count] : drops_by_reason_)
    status->add("dropped: " + reason, count);
  if (!last_reason_.empty())
    status->add("last drop reason", last_reason_);
  dropped_at_report_ = dropped_;
  accepted_at_report_ = accepted_;
}

}  // namespace trinocular_nbv
