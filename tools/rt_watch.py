"""What the scheduler says of the real-time run queues while a run goes on (servo bench rt, servo demo).

RT throttling is watched, not guessed: a sampler reads every CPU's rt_rq from debugfs (sched/debug,
every 20 ms) and records whether any was throttled and the peak real-time time a CPU used in one 1 s
period, against the kernel's budget (sched_rt_runtime_us, 950 ms per second here).
"""
import os
import re
import subprocess
import threading
import time

SCHED_DEBUG = "/sys/kernel/debug/sched/debug"


class ThrottleWatch:
    """Samples every CPU's rt_rq (rt_throttled, rt_time) from debugfs while a run goes on."""

    def __init__(self, period_s=0.02):
        self.period_s, self.throttled, self.peak_ms, self.samples, self.error = period_s, set(), {}, 0, None
        self._stop = threading.Event()
        if not os.path.exists(SCHED_DEBUG):
            subprocess.run(["mount", "-t", "debugfs", "none", "/sys/kernel/debug"], capture_output=True)
        self._thread = threading.Thread(target=self._run, daemon=True)

    def _run(self):
        pat = re.compile(r"^rt_rq\[(\d+)\]:.*?\.rt_throttled\s*:\s*(\d+).*?\.rt_time\s*:\s*([\d.]+)", re.S | re.M)
        while not self._stop.is_set():
            try:
                with open(SCHED_DEBUG) as f:
                    text = f.read()
            except OSError as e:
                self.error = f"{SCHED_DEBUG}: {e}"
                return
            for m in pat.finditer(text):
                cpu, throttled, rt_ms = int(m.group(1)), int(m.group(2)), float(m.group(3))
                if throttled:
                    self.throttled.add(cpu)
                self.peak_ms[cpu] = max(self.peak_ms.get(cpu, 0.0), rt_ms)
            self.samples += 1
            time.sleep(self.period_s)

    def __enter__(self):
        self._thread.start()
        return self

    def __exit__(self, *exc):
        self._stop.set()
        self._thread.join()

    def result(self):
        if self.error or self.samples == 0:
            return {"error": self.error or "no sample"}
        return {"throttled_cpus": sorted(self.throttled), "rt_time_peak_ms": {str(c): round(v, 1) for c, v in sorted(self.peak_ms.items())},
                "samples": self.samples}
