#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <condition_variable>
#include <mutex>
#include <thread>
#include <vector>

#include "trinocular_nbv/ros/latest_only_worker.h"

namespace trinocular_nbv
{
namespace
{

using namespace std::chrono_literals;

// Blocks the handler until released, so a test decides what the worker is doing when it offers.
class Gate
{
public:
  void waitOpen()
  {
    std::unique_lock<std::mutex> lock(mutex_);
    entered_ = true;
    changed_.notify_all();
    changed_.wait(lock, [this] { return open_; });
  }
  void waitEntered()
  {
    std::unique_lock<std::mutex> lock(mutex_);
    changed_.wait(lock, [this] { return entered_; });
  }
  void open()
  {
    std::lock_guard<std::mutex> lock(mutex_);
    open_ = true;
    changed_.notify_all();
  }

private:
  std::mutex mutex_;
  std::condition_variable changed_;
  bool entered_ = false, open_ = false;
};

template <typename Predicate>
bool eventually(Predicate p)
{
  for (int i = 0; i < 500; ++i, std::this_thread::sleep_for(10ms))
    if (p())
      return true;
  return false;
}

TEST(LatestOnlyWorker, ProcessesEveryInputWhenIdle)
{
  std::mutex mutex;
  std::vector<int> seen;
  LatestOnlyWorker<int> worker([&](int& v) {
    std::lock_guard<std::mutex> lock(mutex);
    seen.push_back(v);
  });
  for (int v = 0; v < 5; ++v)
  {
    EXPECT_FALSE(worker.offer(v));
    ASSERT_TRUE(eventually([&] { return worker.counts().processed == static_cast<std::uint64_t>(v + 1); }));
  }
  EXPECT_EQ(seen, (std::vector<int>{ 0, 1, 2, 3, 4 }));
  EXPECT_EQ(worker.counts().superseded, 0u);
}

TEST(LatestOnlyWorker, WhileBusyOnlyTheNewestWaitsAndTheRestAreCounted)
{
  Gate gate;
  std::mutex mutex;
  std::vector<int> seen;
  LatestOnlyWorker<int> worker([&](int& v) {
    if (v == 0)
      gate.waitOpen();
    std::lock_guard<std::mutex> lock(mutex);
    seen.push_back(v);
  });
  EXPECT_FALSE(worker.offer(0));
  gate.waitEntered();
  EXPECT_FALSE(worker.offer(1));  // waits in the slot
  for (int v = 2; v <= 10; ++v)
    EXPECT_TRUE(worker.offer(v));  // each replaces the waiting one
  gate.open();
  ASSERT_TRUE(eventually([&] { return worker.counts().processed == 2; }));
  std::this_thread::sleep_for(50ms);
  const LatestOnlyWorker<int>::Counts counts = worker.counts();
  EXPECT_EQ(counts.offered, 11u);
  EXPECT_EQ(counts.processed, 2u);
  EXPECT_EQ(counts.superseded, 9u);
  EXPECT_EQ(seen, (std::vector<int>{ 0, 10 }));  // the newest is never lost
}

TEST(LatestOnlyWorker, AFastProducerNeverQueuesAndEveryInputIsAccountedFor)
{
  std::atomic<int> in_handler{ 0 }, most_in_handler{ 0 };
  LatestOnlyWorker<std::vector<char>> worker([&](std::vector<char>&) {
    const int now = ++in_handler;
    most_in_handler = std::max(most_in_handler.load(), now);
    std::this_thread::sleep_for(2ms);
    --in_handler;
  });
  std::vector<std::thread> producers;
  for (int t = 0; t < 3; ++t)
    producers.emplace_back([&] {
      for (int i = 0; i < 300; ++i)
        worker.offer(std::vector<char>(1024));
    });
  for (std::thread& p : producers)
    p.join();
  ASSERT_TRUE(eventually([&] {
    const LatestOnlyWorker<std::vector<char>>::Counts c = worker.counts();
    return c.processed + c.superseded == c.offered;
  }));
  const LatestOnlyWorker<std::vector<char>>::Counts counts = worker.counts();
  EXPECT_EQ(counts.offered, 900u);
  EXPECT_GE(counts.processed, 1u);
  EXPECT_GT(counts.superseded, 0u);
  EXPECT_EQ(most_in_handler.load(), 1);
}

TEST(LatestOnlyWorker, StopWaitsForTheHandlingAndIgnoresLaterOffers)
{
  Gate gate;
  std::atomic<bool> finished{ false };
  LatestOnlyWorker<int> worker([&](int&) {
    gate.waitOpen();
    finished = true;
  });
  worker.offer(1);
  gate.waitEntered();
  worker.offer(2);
  std::thread opener([&] {
    std::this_thread::sleep_for(50ms);
    gate.open();
  });
  worker.stop();
  EXPECT_TRUE(finished.load());
  EXPECT_FALSE(worker.offer(3));
  opener.join();
  const LatestOnlyWorker<int>::Counts counts = worker.counts();
  EXPECT_EQ(counts.offered, 2u);
  EXPECT_EQ(counts.processed, 1u);  // the waiting input is dropped at stop
}

}  // namespace
}  // namespace trinocular_nbv
