#include <stdexcept>
#include <string>

#include <diagnostic_msgs/DiagnosticStatus.h>
#include <gtest/gtest.h>

#include "trinocular_nbv/ros/callback_guard.h"

namespace trinocular_nbv
{
namespace
{

struct Receiver
{
  int sum = 0;
  void add(int a, const int& b)
  {
    if (a < 0)
      throw std::invalid_argument("negative");
    sum += a + b;
  }
};

diagnostic_updater::DiagnosticStatusWrapper reportOf(CallbackGuard* guard)
{
  diagnostic_updater::DiagnosticStatusWrapper status;
  guard->report(status);
  return status;
}

TEST(CallbackGuard, CatchesStandardAndUnknownExceptions)
{
  CallbackGuard guard("/test");
  EXPECT_TRUE(guard.run("ok", [] {}));
  EXPECT_FALSE(guard.run("standard", [] { throw std::runtime_error("boom"); }));
  EXPECT_FALSE(guard.run("unknown", [] { throw 42; }));
  EXPECT_EQ(guard.count(), 2u);
}

TEST(CallbackGuard, LetsThreadInterruptionThrough)
{
  CallbackGuard guard("/test");
  EXPECT_THROW(guard.run("interrupted", [] { throw boost::thread_interrupted(); }), boost::thread_interrupted);
  EXPECT_EQ(guard.count(), 0u);
}

TEST(CallbackGuard, MemberForwardsArgumentsAndDropsWhatThrows)
{
  CallbackGuard guard("/test");
  Receiver receiver;
  auto callback = guard.member("add", &Receiver::add, &receiver);
  callback(2, 3);
  callback(-1, 3);  // throws inside: dropped
  callback(1, 1);
  EXPECT_EQ(receiver.sum, 7);
  EXPECT_EQ(guard.count(), 1u);
}

TEST(CallbackGuard, ReportIsErrorUntilAReportPassesWithoutException)
{
  CallbackGuard guard("/test");
  EXPECT_EQ(reportOf(&guard).level, diagnostic_msgs::DiagnosticStatus::OK);
  guard.run("map", [] { throw std::runtime_error("bad cell"); });
  const diagnostic_updater::DiagnosticStatusWrapper failed = reportOf(&guard);
  EXPECT_EQ(failed.level, diagnostic_msgs::DiagnosticStatus::ERROR);
  EXPECT_NE(failed.message.find("map: bad cell"), std::string::npos) << failed.message;
  const diagnostic_updater::DiagnosticStatusWrapper next = reportOf(&guard);
  EXPECT_EQ(next.level, diagnostic_msgs::DiagnosticStatus::OK);
  bool counted = false;
  for (const auto& kv : next.values)
    counted |= kv.key == "exceptions: map" && kv.value == "1";
  EXPECT_TRUE(counted);
}

}  // namespace
}  // namespace trinocular_nbv
