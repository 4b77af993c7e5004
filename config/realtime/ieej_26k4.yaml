# The real-time settings of the IEEJ benchmark's scenarios at its real rate, 26.4 kHz (T = 37.9 us), which
# a scenario takes with `realtime: { include: ../realtime/ieej_26k4.yaml }` (docs/scenarios.md, "include";
# a key written beside the include overrides the one here). docs/timing.md, "The wake-up strategy",
# measured with `servo bench rt`: plant and controller share CPU 1, the controller above the plant, so the
# answer runs the moment y_k is out (no cross-CPU wake-up); nothing else runs on CPU 1; the plant's clock
# spins (SCHED_OTHER, nice -20) instead of sleeping: on a 2-CPU virtual machine a sleep and wake-up per
# sample cost 0.83 of the core in real-time time and RT throttling stopped the loop once a second.
time_scale: 1.0
plant_clock: spin
reserve_plant_cpu: true
# The loop's CPU belongs to the loop (docs/launch.md, "CPU shield", with the loaded runs shielded and not
# that decided it): every movable task and IRQ leaves CPU 1 for the run and is put back on every exit;
# `--no-shield` turns it off for one launch.
shield: true
controller: { priority: 81, cpu: 1 }
lead_samples: 512               # 19 ms of reference ahead: the refgen shares CPU 0 with the monitor and the bridge
