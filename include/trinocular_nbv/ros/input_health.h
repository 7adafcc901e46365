#pragma once

#include <cstdint>
#include <map>
#include <mutex>
#include <string>

#include <diagnostic_updater/DiagnosticStatusWrapper.h>
#include <ros/time.h>

namespace trinocular_nbv
{

/**
 * @brief Book-keeping of dropped inputs for a nodelet's diagnostics: counts per reason and the last
 * reason, so a user sees in one place why frames are lost.
 *
 * Thread-safe: callbacks record, the diagnostics timer reports.
 */
class InputHealth
{
public:
  /// @brief Records a dropped input and why.
  void drop(const std::string& reason);
  /// @brief Records an input that was processed.
  void accept();
  /**
   * @brief Adds the counts to a diagnostic status and raises it to WARN when an input was dropped since
   * the last report (ERROR when none was accepted in that time).
   */
  void report(diagnostic_updater::DiagnosticStatusWrapper* status);

private:
  std::mutex mutex_;
  std::map<std::string, std::uint64_t> drops_by_reason_;
  std::string last_reason_;
  std::uint64_t accepted_ = 0, dropped_ = 0;
  std::uint64_t accepted_at_report_ = 0, dropped_at_report_ = 0;
};

}  // namespace trinocular_nbv
