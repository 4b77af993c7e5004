#pragma once
// For the tests that a FIFO named as a file is refused at once, never opened for a blocking read:
// the reader runs while a writer thread stands by; should the reader block in open() (the old
// behaviour), the writer opens the FIFO's write end after 3 s and closes it, so the read ends (with
// another message, and late) instead of hanging the test.
#include <fcntl.h>
#include <unistd.h>

#include <chrono>
#include <condition_variable>
#include <mutex>
#include <string>
#include <thread>

namespace hddservo::test_support {

// Runs `read()` (returns the refusal's text); returns that text and the seconds it took.
template <class Read>
std::pair<std::string, double> read_with_the_fifo_released_after_3_s(const std::string& fifo,
                                                                     Read&& read) {
  std::mutex m;
  std::condition_variable cv;
  bool done = false;
  std::thread writer([&] {
    std::unique_lock<std::mutex> lock(m);
    if (cv.wait_for(lock, std::chrono::seconds(3), [&] { return done; })) return;
    const int fd = ::open(fifo.c_str(), O_WRONLY | O_NONBLOCK);
    if (fd >= 0) ::close(fd);
  });
  const auto start = std::chrono::steady_clock::now();
  std::string text = read();
  const double elapsed_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  {
    std::lock_guard<std::mutex> lock(m);
    done = true;
  }
  cv.notify_all();
  writer.join();
  return {text, elapsed_s};
}

}  // namespace hddservo::test_support
