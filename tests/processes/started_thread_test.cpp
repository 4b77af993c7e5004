// A real-time thread's start-up (processes/started_thread.hpp): the main thread goes on only once
// it is done, and a start-up error is rethrown on the main thread with its own text.
#include "processes/started_thread.hpp"

#include <gtest/gtest.h>

#include <stdexcept>

namespace hddservo {
namespace {

TEST(StartedThread, TheMainThreadGoesOnOnlyAfterTheStartUpAndTheLoopRunsOn) {
  std::atomic<int> step{0};
  std::atomic<bool> release{false};
  StartedThread t([&](const std::function<void()>& started) {
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
    step = 1;
    started();
    while (!release.load()) std::this_thread::yield();
    step = 2;
  });
  t.wait_started();
  EXPECT_EQ(step.load(), 1);
  release = true;
  t.join();
  EXPECT_EQ(step.load(), 2);
}

TEST(StartedThread, AStartUpErrorIsRethrownWithItsText) {
  StartedThread t([](const std::function<void()>&) {
    throw std::runtime_error("refgen: no controller within 5 s");
  });
  try {
    t.wait_started();
    FAIL() << "no exception";
  } catch (const std::runtime_error& e) {
    EXPECT_STREQ(e.what(), "refgen: no controller within 5 s");
  }
}

}  // namespace
}  // namespace hddservo
