#include "transport/process.hpp"

#include <sys/prctl.h>
#include <unistd.h>

#include <spdlog/spdlog.h>

#include <cstdio>

#include "hddservo/event_t.hpp"

namespace hddservo {

volatile std::sig_atomic_t g_stop_requested = 0;

namespace {
void on_stop_signal(int) { g_stop_requested = 1; }
}  // namespace

void install_stop_handlers() {
  struct sigaction sa {};
  sa.sa_handler = on_stop_signal;
  sigemptyset(&sa.sa_mask);
  sigaction(SIGINT, &sa, nullptr);
  sigaction(SIGTERM, &sa, nullptr);
}

void die_with_parent() {
  prctl(PR_SET_PDEATHSIG, SIGTERM);
  if (getppid() == 1) g_stop_requested = 1;  // the parent is already gone
}

void publish_event(LcmBus& bus, int32_t sender, const std::string& process, const std::string& kind,
                   const std::string& text, int64_t seq, int64_t ref_id) {
  hddservo::event_t e;
  e.seq = seq;
  e.sender_id = sender;
  e.t_mono_ns = monotonic_ns();
  e.process = process;
  e.kind = kind;
  e.ref_id = ref_id;
  e.text = text;
  bus.lcm().publish(channel::event, &e);
}

int run_process(const char* process, const std::function<int()>& body) {
  install_stop_handlers();
  die_with_parent();
  try {
    return body();
  } catch (const std::exception& e) {
    spdlog::error("{}: {}", process, e.what());
    return 2;
  }
}

RtStatus enter_realtime_or_warn(const std::string& process, int priority, int cpu, bool allow_rt,
                                bool spinner) {
  RtRequest r;
  r.priority = allow_rt && !spinner ? priority : 0;
  r.spinner = allow_rt && spinner;
  r.cpu = cpu;
  r.lock_memory = allow_rt;
  const RtStatus s = enter_realtime(r);
  if (!s.realtime()) spdlog::warn("{}", s.banner(process));
  return s;
}

}  // namespace hddservo
