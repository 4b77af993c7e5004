#pragma once
// A process's real-time thread whose start-up (entering real time, making its transport, waiting
// for its peers) must be over before the main thread goes on, and whose start-up error is the
// process's: the refgen's loop runs on one beside its non-real-time main thread (seek planning
// allocates).
#include <atomic>
#include <chrono>
#include <exception>
#include <functional>
#include <thread>

namespace hddservo {

class StartedThread {
 public:
  // Runs body(started) on a new thread; the body calls started() once its start-up is done. An
  // exception from the body ends the thread; before started() it is the start-up's error
  // (wait_started rethrows it).
  explicit StartedThread(std::function<void(const std::function<void()>& started)> body)
      : thread_([this, body = std::move(body)] {
          try {
            body([this] { started_.store(true); });
          } catch (...) {
            if (!started_.load()) error_ = std::current_exception();
            started_.store(true);
          }
        }) {}
  StartedThread(const StartedThread&) = delete;
  StartedThread& operator=(const StartedThread&) = delete;
  ~StartedThread() { join(); }

  // Waits (polling every millisecond) until the body called started() or failed; a start-up error
  // is rethrown after the thread has ended.
  void wait_started() {
    while (!started_.load()) std::this_thread::sleep_for(std::chrono::milliseconds(1));
    if (error_) {
      join();
      std::rethrow_exception(error_);
    }
  }
  void join() {
    if (thread_.joinable()) thread_.join();
  }

 private:
  std::atomic<bool> started_{false};
  std::exception_ptr error_;  // written before the release of started_, read after it
  std::thread thread_;        // last: it starts once the members above exist
};

}  // namespace hddservo
