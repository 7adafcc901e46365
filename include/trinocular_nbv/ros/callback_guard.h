#pragma once

#include <cstdint>
#include <exception>
#include <map>
#include <mutex>
#include <string>
#include <utility>

#include <boost/thread/exceptions.hpp>
#include <diagnostic_updater/DiagnosticStatusWrapper.h>
#include <ros/time.h>

namespace trinocular_nbv
{

/**
 * @brief The nodelet boundary for exceptions. A callback wrapped by member() (subscriptions, timers,
 * message_filters, action servers) catches what escapes it: the input that raised it is dropped, the
 * exception logged (at most every 5 s per callback) and counted, and report() turns the diagnostic status
 * ERROR until a report passes without one. Nothing reaches the manager's threads, so one bad input or bug
 * costs that input, not the manager and every nodelet loaded in it. boost::thread_interrupted passes
 * (a nodelet's threads stop by it).
 *
 * Thread-safe: callbacks of any thread record, the diagnostics timer reports.
 */
class CallbackGuard
{
public:
  /// @param[in] nodelet_name the nodelet's name (getName()), for the error log
  explicit CallbackGuard(std::string nodelet_name) : nodelet_name_(std::move(nodelet_name)) {}

  /// @brief Runs f; returns false when it threw (the exception recorded under `callback`).
  template <typename F>
  bool run(const char* callback, F&& f)
  {
    try
    {
      f();
      return true;
    }
    catch (const boost::thread_interrupted&)
    {
      throw;
    }
    catch (const std::exception& e)
    {
      caught(callback, e.what());
    }
    catch (...)
    {
      caught(callback, "an exception of unknown type");
    }
    return false;
  }

  /// @brief A callable forwarding its arguments to object->method under run(): pass it where a boost::function
  /// is expected (nh.subscribe<M>(topic, queue, guard.member(...)), createTimer, registerCallback).
  template <typename T, typename... Args>
  auto member(const char* callback, void (T::*method)(Args...), T* object)
  {
    return [this, callback, method, object](Args... args) { run(callback, [&] { (object->*method)(args...); }); };
  }

  /**
   * @brief Adds the counts to a diagnostic status; ERROR naming the callback and the exception when one
   * was caught since the last report. A diagnostic task: diagnostic_updater::Updater::add("callbacks", guard,
   * &CallbackGuard::report).
   */
  void report(diagnostic_updater::DiagnosticStatusWrapper& status);

  /// @brief Exceptions caught so far.
  std::uint64_t count() const;

private:
  void caught(const char* callback, const std::string& what);

  const std::string nodelet_name_;
  mutable std::mutex mutex_;
  std::map<std::string, std::uint64_t> by_callback_;
  std::map<std::string, ros::WallTime> last_logged_;
  std::string last_;
  std::uint64_t caught_ = 0, caught_at_report_ = 0;
};

}  // namespace trinocular_nbv
