#pragma once

#include <condition_variable>
#include <cstdint>
#include <functional>
#include <mutex>
#include <optional>
#include <thread>
#include <utility>

namespace trinocular_nbv
{

/**
 * @brief One worker thread that processes only the newest input. offer() returns at once: when the worker is
 * busy, the input waits in a single slot, and a newer offer replaces it (the older one is dropped and counted).
 * So a producer faster than the handler costs frames, never memory or latency: at most one input waits, and
 * an input waits at most one handling. A subscriber callback that offers never blocks the manager's threads,
 * and the callback queue behind it never fills (where roscpp would drop without a count).
 *
 * Thread-safe: any thread may offer; the handler runs on the worker thread only, one input at a time.
 */
template <typename T>
class LatestOnlyWorker
{
public:
  struct Counts
  {
    std::uint64_t offered = 0;     ///< inputs given to offer() before stop()
    std::uint64_t processed = 0;   ///< inputs the handler returned from
    std::uint64_t superseded = 0;  ///< inputs replaced by a newer one before the worker took them
  };

  /// @param[in] handler called on the worker thread for each input taken; it should not throw (wrap it in a
  /// CallbackGuard): an exception that escapes ends the process, as on any thread
  explicit LatestOnlyWorker(std::function<void(T&)> handler)
    : handler_(std::move(handler)), thread_([this] { loop(); })
  {
  }

  ~LatestOnlyWorker() { stop(); }

  LatestOnlyWorker(const LatestOnlyWorker&) = delete;
  LatestOnlyWorker& operator=(const LatestOnlyWorker&) = delete;

  /// @brief Hands input to the worker; returns true when it replaced a waiting one. Ignored after stop().
  bool offer(T input)
  {
    bool replaced = false;
    {
      std::lock_guard<std::mutex> lock(mutex_);
      if (stopping_)
        return false;
      ++counts_.offered;
      replaced = pending_.has_value();
      if (replaced)
        ++counts_.superseded;
      pending_ = std::move(input);
    }
    wake_.notify_one();
    return replaced;
  }

  /// @brief Waits for the handling under way, drops a waiting input (not counted) and joins the thread.
  void stop()
  {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      stopping_ = true;
      pending_.reset();
    }
    wake_.notify_one();
    if (thread_.joinable())
      thread_.join();
  }

  Counts counts() const
  {
    std::lock_guard<std::mutex> lock(mutex_);
    return counts_;
  }

private:
  void loop()
  {
    std::unique_lock<std::mutex> lock(mutex_);
    while (true)
    {
      wake_.wait(lock, [this] { return stopping_ || pending_.has_value(); });
      if (stopping_)
        return;
      T input = std::move(*pending_);
      pending_.reset();
      lock.unlock();
      handler_(input);
      lock.lock();
      ++counts_.processed;
    }
  }

  const std::function<void(T&)> handler_;
  mutable std::mutex mutex_;
  std::condition_variable wake_;
  std::optional<T> pending_;
  Counts counts_;
  bool stopping_ = false;
  std::thread thread_;  // last: it starts after the members it uses
};

}  // namespace trinocular_nbv
