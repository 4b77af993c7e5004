#include "transport/shm_transport.hpp"

#include <fcntl.h>
#include <sched.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <thread>
#include <vector>

#include "common/rt_loop.hpp"
#include "iceoryx_hoofs/log/logmanager.hpp"
#include "iceoryx_posh/mepoo/chunk_header.hpp"
#include "iceoryx_posh/popo/untyped_publisher.hpp"
#include "iceoryx_posh/popo/untyped_subscriber.hpp"
#include "iceoryx_posh/popo/wait_set.hpp"
#include "iceoryx_posh/runtime/posh_runtime.hpp"
#include "transport/lcm_bus.hpp"

namespace hddservo::transport {

namespace {

// Every subscriber queue holds 256 messages (iceoryx's build-time maximum): 9.7 ms of positions at
// 26.4 kHz. A subscriber further behind loses its oldest messages and the publisher never waits,
// except in lockstep (Delivery): there the monitor's queues block the loop's publishers instead.
constexpr uint64_t kQueueCapacity = 256;

iox::capro::ServiceDescription service(HotChannel channel) {
  return {"hddservo",
          iox::capro::IdString_t(iox::cxx::TruncateToCapacity, lcm_channel_name(channel)), "lcm"};
}

void join_namespace(const std::string& pid, const char* which, int nstype) {
  const std::string path = "/proc/" + pid + "/ns/" + which;
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0 || ::setns(fd, nstype) != 0) {
    const std::string why = std::strerror(errno);
    if (fd >= 0) ::close(fd);
    throw TransportError("shm transport: cannot join the launch's " + std::string(which) +
                         " namespace (" + path + "): " + why);
  }
  ::close(fd);
}

class ShmLoopTransport final : public LoopTransport {
 public:
  ShmLoopTransport(WaitPolicy wait, Delivery delivery) : wait_(wait), delivery_(delivery) {}
  TransportKind kind() const noexcept override { return TransportKind::shm; }

  using LoopTransport::subscribe;
  void subscribe(HotChannel channel, RawHandler handler, Wake wake) override {
    iox::popo::SubscriberOptions options;
    options.queueCapacity = kQueueCapacity;
    options.historyRequest = 0;
    options.queueFullPolicy = delivery_ == Delivery::lossless
                                  ? iox::popo::QueueFullPolicy::BLOCK_PRODUCER
                                  : iox::popo::QueueFullPolicy::DISCARD_OLDEST_DATA;
    auto& sub = subscribers_.emplace_back(
        Subscription{std::make_unique<iox::popo::UntypedSubscriber>(service(channel), options),
                     std::move(handler), channel, nullptr});
    // Only a waking channel's subscriber is attached to the wait set: a message on any other is
    // posted to no one (iceoryx notifies only attached subscribers) and is taken at the next drain.
    if (wake == Wake::on_message)
      waitset_.attachState(*sub.subscriber, iox::popo::SubscriberState::HAS_DATA)
          .or_else([&](auto) {
            throw TransportError(std::string("shm transport: cannot wait on ") +
                                 lcm_channel_name(channel));
          });
  }

  void advertise(HotChannel channel) override {
    iox::popo::PublisherOptions options;
    options.historyCapacity = 0;
    // A blocking subscriber holds up a publisher only if both ask for it: in real time none does.
    options.subscriberTooSlowPolicy = delivery_ == Delivery::wait_for_lossless
                                          ? iox::popo::ConsumerTooSlowPolicy::WAIT_FOR_CONSUMER
                                          : iox::popo::ConsumerTooSlowPolicy::DISCARD_OLDEST_DATA;
    publishers_[static_cast<int>(channel)] =
        std::make_unique<iox::popo::UntypedPublisher>(service(channel), options);
  }

  bool wait_for_subscribers(double timeout_s) override {
    return wait_until(timeout_s, [&] {
      for (auto& p : publishers_)
        if (p && !p->hasSubscribers()) return false;
      return true;
    });
  }
  bool wait_for_subscriptions(double timeout_s) override {
    return wait_until(timeout_s, [&] {
      for (auto& s : subscribers_)
        if (s.subscriber->getSubscriptionState() != iox::SubscribeState::SUBSCRIBED) return false;
      return true;
    });
  }

  bool publish_bytes(HotChannel channel, const uint8_t* data, int size) noexcept override {
    iox::popo::UntypedPublisher* pub = publishers_[static_cast<int>(channel)].get();
    if (pub == nullptr || size <= 0) return false;
    auto chunk = pub->loan(static_cast<uint32_t>(size));
    if (chunk.has_error()) return false;  // the pool is exhausted: subscribers hold every chunk
    std::memcpy(chunk.value(), data, static_cast<size_t>(size));
    pub->publish(chunk.value());
    return true;
  }

  int dispatch(int64_t timeout_ns) noexcept override {
    int handled = drain();
    if (handled > 0 || timeout_ns <= 0) return handled;
    if (wait_.spin_ns >
        0) {  // bounded spin: poll before paying for a futex wake (README, wake-up strategy)
      const int64_t until = monotonic_ns() + std::min(wait_.spin_ns, timeout_ns);
      while (handled == 0 && monotonic_ns() < until) handled = drain();
      if (handled > 0) return handled;
      timeout_ns -= wait_.spin_ns;
      if (timeout_ns <= 0) return 0;
    }
    // A semaphore in shared memory, posted by the publisher: a futex wake. The notification vector
    // lives on the stack (fixed capacity); we only need to know that something came.
    (void)waitset_.timedWait(
        iox::units::Duration::fromNanoseconds(static_cast<unsigned long long>(timeout_ns)));
    return drain();
  }

 private:
  void report_losses(HotChannel channel, std::function<void()> on_loss) override {
    for (auto& s : subscribers_)
      if (s.channel == channel) s.on_loss = on_loss;
  }

  struct Subscription {
    std::unique_ptr<iox::popo::UntypedSubscriber> subscriber;
    RawHandler handler;
    HotChannel channel;
    std::function<void()>
        on_loss;  // report_losses: called in the stream where the queue lost messages
  };

  template <typename Done>
  static bool wait_until(double timeout_s, Done done) {
    const int64_t until = monotonic_ns() + static_cast<int64_t>(timeout_s * 1e9);
    while (!done()) {
      if (monotonic_ns() > until) return false;
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
    return true;
  }

  int drain() noexcept {
    int handled = 0;
    for (auto& s : subscribers_) {
      for (;;) {
        if (s.on_loss && s.subscriber->hasMissedData()) s.on_loss();  // before every take: in place
        auto taken = s.subscriber->take();
        if (taken.has_error()) break;
        const void* payload = taken.value();
        const auto* header = iox::mepoo::ChunkHeader::fromUserPayload(payload);
        s.handler(static_cast<const uint8_t*>(payload),
                  static_cast<int>(header->userPayloadSize()));
        s.subscriber->release(payload);
        ++handled;
      }
    }
    return handled;
  }

  WaitPolicy wait_;
  Delivery delivery_;
  std::vector<Subscription> subscribers_;
  std::array<std::unique_ptr<iox::popo::UntypedPublisher>, kHotChannelCount> publishers_{};
  iox::popo::WaitSet<> waitset_;
};

}  // namespace

void prepare_shm_process(const std::string& process) {
  if (const char* pid = std::getenv(kShmNamespaceEnv); pid != nullptr && *pid != '\0') {
    join_namespace(pid, "ipc", CLONE_NEWIPC);
    join_namespace(pid, "mnt", CLONE_NEWNS);
  }
  // RouDi's socket: without it iceoryx would wait a minute and then abort.
  const int64_t until = monotonic_ns() + 5'000'000'000;
  struct stat st {};
  while (::stat("/tmp/roudi", &st) != 0) {
    if (monotonic_ns() > until)
      throw TransportError(
          process + ": no iceoryx RouDi (no /tmp/roudi socket" +
          (std::getenv(kShmNamespaceEnv) ? std::string(" in the launch's namespace")
                                         : std::string()) +
          "): run the loop through `servo launch`, which starts one per launch, or use "
          "realtime.transport: lcm");
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  // iceoryx logs its registration at debug level to stdout: keep the process logs to what matters
  // (and without its "Log level set to" line, which kDisplayLogLevel printed at the top of every
  // process log).
  iox::log::LogManager::GetLogManager().SetDefaultLogLevel(iox::log::LogLevel::kWarn,
                                                           iox::log::LogLevelOutput::kHideLogLevel);
  const std::string name = "hdd_" + process;
  iox::runtime::PoshRuntime::initRuntime(
      iox::RuntimeName_t(iox::cxx::TruncateToCapacity, name.c_str()));
}

std::unique_ptr<LoopTransport> make_shm_transport(WaitPolicy wait, Delivery delivery) {
  return std::make_unique<ShmLoopTransport>(wait, delivery);
}

std::string pin_directory(const std::string& dir) {
  const int fd =
      ::open(dir.c_str(), O_PATH | O_DIRECTORY);  // never closed: the path lives as long as we do
  if (fd < 0) throw TransportError(dir + ": cannot open the folder: " + std::strerror(errno));
  return "/proc/self/fd/" + std::to_string(fd);
}

}  // namespace hddservo::transport
