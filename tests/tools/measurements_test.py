#!/usr/bin/env python3
"""tools/measurements on fixtures in the tools' own JSON formats (tests/tools/measurements_data/): the
`servo bench rt` records (tools/bench_rt: an old one with a sidecar, one idle and loaded with each process's
CPU, one whose loaded cells failed), the demo's demo.json (tools/demo) and `servo mutate --json`
(tools/mutate). Each expected cell below is worked out by hand from the fixture's numbers (a ratio of
0.0011 is "0.11 %", 32000 ns is "32 µs"), not copied from the generator's output."""
import json
import os
import shutil
import subprocess
import sys
import tempfile
import unittest

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
TOOL = os.path.join(ROOT, "tools", "measurements")
FIXTURES = os.path.join(ROOT, "tests", "tools", "measurements_data")


def run(*args):
    return subprocess.run([sys.executable, TOOL, *args], capture_output=True, text=True)


class Generated(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.tmp = tempfile.mkdtemp(prefix="measurements_test_")
        r = run("--data", FIXTURES, "--out", cls.tmp)
        assert r.returncode == 0, r.stderr
        cls.page = {}
        for name in os.listdir(cls.tmp):
            with open(os.path.join(cls.tmp, name), encoding="utf-8") as f:
                cls.page[name] = f.read()

    @classmethod
    def tearDownClass(cls):
        shutil.rmtree(cls.tmp)

    def test_every_page_is_written_and_those_without_data_say_so(self):
        self.assertEqual(sorted(self.page), ["README.md", "bench_rt.md", "demo.md", "ieej.md", "loop.md", "mutation.md",
                                             "papers.md"])
        self.assertIn("No run recorded.", self.page["ieej.md"])
        self.assertEqual(self.page["papers.md"].count("No run recorded."), 2)  # fssmc, shim
        self.assertIn("| [The real-time bench](bench_rt.md) | `bench_rt*.json` | 3 |", self.page["README.md"])

    def test_bench_rt_heading_takes_the_date_from_the_json_and_the_rest_from_the_sidecar(self):
        p = self.page["bench_rt.md"]
        self.assertIn("### 2026-12-20 · testbox (2 CPUs, x86_64)", p)
        self.assertIn("- command: `./servo bench rt --long 60`", p)
        self.assertIn("date from `bench_rt.json`; machine and command from `bench_rt.meta.json`", p)

    def test_bench_rt_cells(self):
        p = self.page["bench_rt.md"]
        # the 5 kHz row: cyclictest, bare loop (0.0032, 0.0002), trio over shm (plant 0, 0.0011; PES 0.10412)
        self.assertIn("| 5 kHz (200 µs) | 21 / 47 µs, 0.12 % | 0.32 % miss, 0.02 % overrun, wake p99 31 µs, exec p99 21 µs | "
                      "0.00 % miss, 0.11 % overrun, exec p99 43 µs; PES 3σ 0.1041; not throttled (peak 128 / 282 ms) | ", p)
        self.assertIn("failed: the plant sent no timing report", p)  # the error's last line
        self.assertIn("1.34 % miss, 0.25 % overrun, exec p99 51 µs; PES 3σ 0.1071; throttling not watched; RETRACT; "
                      "relay hop p50 / p99 position 32 / 109 µs, control 12 / 37 µs", p)
        self.assertIn("| futex wake across CPUs (controller on CPU 0) | 4.44 % miss, 1.57 % overrun, wake p99 40 µs, "
                      "exec p99 26 µs | failed: no summary |", p)
        self.assertIn("13.27 % miss, 5.59 % overrun, exec p99 27 µs; PES 3σ 747.6; throttled CPU 1 (peak 874 / 951 ms); RETRACT", p)
        self.assertIn("One long trio run over shm at 26.4 kHz: 0.00 % miss, 0.97 % overrun, exec p99 62 µs; PES 3σ 0.1038;", p)
        self.assertIn("Kernel 6.18.44-test, 2 CPUs, 5 s per cell; RT throttling (the kernel's log): not activated.", p)

    def test_bench_rt_record_with_its_own_date_machine_commit_and_command_needs_no_sidecar(self):
        p = self.page["bench_rt.md"]
        self.assertIn("### 2026-12-22T10:00:00 · testbox (2 CPUs, x86_64), kernel 6.18.44-test, load average 0.20 at "
                      "the start", p)
        self.assertIn("- command: `./servo bench rt --seconds 10 --rates 10000,26400` (commit abc1234)", p)
        self.assertIn("(date, machine and command from `bench_rt-idle-and-loaded.json`)", p)
        # newest first: the 22nd, the 21st, the 20th
        self.assertLess(p.index("2026-12-22T10:00:00"), p.index("2026-12-21T10:00:00"))
        self.assertLess(p.index("2026-12-21T10:00:00"), p.index("### 2026-12-20 "))

    def test_bench_rt_loaded_column_puts_each_loaded_cell_beside_its_ratio_to_the_unloaded_one(self):
        p = self.page["bench_rt.md"]
        self.assertIn("| loaded (`stress-ng --cpu 2`): cyclictest and the trio over shm, × loaded / unloaded |", p)
        # cyclictest p99 60 / 40 = 1.50, late 0.05 / 0.02 = 2.50; the plant's wake p99 24 / 16 = 1.50, its misses
        # 0.006 / 0.004 = 1.50; the observers 0.15 + 0.08 = 0.230 against 0.12 + 0.06 = 0.180: x1.28
        self.assertIn("| 26.4 kHz (38 µs) | 20 / 40 µs, 2.00 % | 30.00 % miss, 5.00 % overrun, wake p99 50 µs, exec p99 25 µs | "
                      "0.40 % miss, 0.00 % overrun, exec p99 40 µs; PES 3σ 0.1051; not throttled (peak 250 / 400 ms) | "
                      "failed: the controller sent no timing report | - | "
                      "cyclictest 22 / 60 µs, 5.00 % late (p99 ×1.50, late ×2.50); "
                      "trio 0.60 % miss, 0.10 % overrun, exec p99 44 µs; PES 3σ 0.1049; not throttled (peak 300 / 500 ms); "
                      "plant wake p99 24 µs (×1.50), miss ×1.50, observers' CPU 0.230 (×1.28); "
                      "rate 99.80 % of nominal, 10 emulator stalls (0.004 s) |", p)
        # a rate the load was not run at has no loaded cell
        self.assertRegex(p, r"\| 10 kHz \(100 µs\) \|[^\n]*\| - \| - \|\n")
        # a loaded cell whose measurements failed says so, with no ratio
        self.assertIn("| failed: servo launch: refused | - | cyclictest failed; trio failed: launch: the plant did not start |", p)
        # a run without a load (the oldest fixture) says the column was not measured
        self.assertIn("| loaded (not measured): cyclictest and the trio over shm, × loaded / unloaded |", p)

    def test_bench_rt_cpu_table_is_each_process_share_and_the_observers_sum_against_a_fifth_of_a_core(self):
        p = self.page["bench_rt.md"]
        run = p.split("### 2026-12-22T10:00:00")[1].split("### 2026-12-21")[0]
        expected = "\n".join([
            "| trio launch | plant | controller | refgen | monitor | bridge | relay | roudi | bridge + monitor, whole life | "
            "bridge + monitor in the run (≤ 0.2) |",
            "|---|---|---|---|---|---|---|---|---|---|",
            # 0.05 + 0.04; over LCM there is no bridge: the monitor alone; no in-run figure: judged on the whole life
            "| 10 kHz, trio over shm | 0.500 | 0.100 | 0.010 | 0.050 | 0.040 | - | 0.010 | 0.090 (within) | - |",
            "| 10 kHz, trio over LCM | 0.450 | 0.300 | 0.020 | 0.110 | - | - | - | 0.110 (within) | - |",
            # whole life 0.12 + 0.06 = 0.18, in the run 0.08 + 0.05 = 0.13 (the judged one);
            # loaded 0.15 + 0.08 = 0.23 whole life, in the run 0.13 + 0.09 = 0.22 > 0.2
            "| 26.4 kHz, trio over shm | 0.700 | 0.250 | 0.030 | 0.120 | 0.060 | - | 0.025 | 0.180 | 0.130 (within) |",
            "| 26.4 kHz, trio over LCM | - | - | - | - | - | - | - | failed | - |",
            "| 26.4 kHz, trio over shm under `stress-ng --cpu 2` | 0.700 | 0.260 | 0.040 | 0.150 | 0.080 | - | 0.030 | 0.230 | "
            "0.220 (OVER) |",
            "| 26.4 kHz, futex wake across CPUs (controller on CPU 0) | - | - | - | - | - | - | - | failed | - |",
            # 0.19 + 0.05 = 0.24; the relay is not an observer
            "| 26.4 kHz, one CPU, controller above the plant, plant wakes on time | 0.600 | 0.200 | - | 0.190 | 0.050 | 0.330 | - | "
            "0.240 (OVER) | - |"])
        self.assertIn("by the whole-life sum):\n\n" + expected + "\n", run)
        # a record without a `cpu` section (written before the launcher recorded one) is not a zero
        partial = p.split("### 2026-12-21T10:00:00")[1].split("### 2026-12-20")[0]
        self.assertIn("| trio launch | bridge + monitor, whole life | bridge + monitor in the run (≤ 0.2) |\n|---|---|---|\n"
                      "| 26.4 kHz, trio over shm | not recorded | - |\n"
                      "| 26.4 kHz, trio over LCM | failed | - |\n| 26.4 kHz, trio over shm under `stress-ng --cpu 2` | failed | - |\n",
                      partial)

    def test_demo_page(self):
        p = self.page["demo.md"]
        # the JSON's own date wins over the sidecar's
        self.assertIn("### 2026-12-20T11:41:05 · testbox (2 CPUs, x86_64)", p)
        self.assertNotIn("ignored", p)
        self.assertIn("Launch options: `--transport shm`.", p)
        self.assertIn("**seek** (`demo_seek_ieej`): passed, 52800 of 52800 samples, launch exit 0.", p)
        self.assertIn("| PES 3σ [track] | 0.0607 | 0.0541 |", p)
        self.assertIn("| seek 1: 0 → 1 settling [ms] | 0.27 | 0.38 |", p)
        self.assertIn("| seek 2: 1 → 10001 settling [ms] | not settled | 6.06 |", p)
        self.assertIn("| plant | 0.00 % | 1.93 % | 25 | 60 | 0.71 |", p)
        self.assertNotIn("| controller |", p)  # no timing report: no row
        self.assertIn("RT throttling: none; most real-time time in one 1 s period: CPU 0 120 ms, CPU 1 458 ms.", p)
        self.assertIn("**follow** (`ieej_follow`): FAILED, 220176 of 220176 samples, launch exit 1.", p)
        self.assertIn("| NRPE 3σ [% TP] | 8.25 | 8.17 |", p)
        self.assertIn("| RPEpp [% TP] | 10.85 | 10.92 |", p)
        self.assertIn("RT throttling: on CPU 1;", p)
        self.assertIn("- failure: criterion pes_3sigma_max: 0.31 > 0.25", p)

    def test_demo_series_is_a_row_per_run_and_part_bad_runs_included_then_the_ranges(self):
        p = self.page["demo.md"]
        self.assertIn("### 2026-12-21T09:00:00 · testbox (2 CPUs, x86_64), kernel 6.18.44-test, load average 0.50 at the start", p)
        self.assertIn("- command: `./servo demo --repeat 2` (commit def5678)", p)
        # 0.0550 / 0.0500 = 1.100; the worst of 0.40 and 6.50 ms live, of 0.38 and 6.06 in sim; 4.2 ms of stalls
        self.assertIn("| 1 | seek | passed | 0.0550 / 0.0500 (1.100) | - | 6.50 (6.06) | 12 | 3 (4.2 ms) |", p)
        self.assertIn("| 1 | follow | passed | 0.1000 / 0.1000 (1.000) | 8.25 (8.17) | - | 0 | 0 (0.0 ms) |", p)
        self.assertIn("| 2 | seek | FAILED: seek 2 settled in 13.6 ms, more than the 7 ms allowed | 0.0600 / 0.0500 (1.200) | - | "
                      "not settled (6.06) | 40 | 7 (12.5 ms) |", p)
        self.assertIn("| 3 | - | no summary: a launch wrote no summary |", p)
        # run 1 passed both parts; run 2 failed one; run 3 has none: 1 of 3, ratios 1.000 .. 1.200
        self.assertIn("1 of 3 runs passed; PES 3σ live / sim from 1.000 to 1.200.", p)
        self.assertLess(p.index("## Repeated runs"), p.index("## Single runs"))

    def test_mutation_page_totals_then_survivors_by_id(self):
        p = self.page["mutation.md"]
        self.assertIn("### 2026-12-21 · testbox (2 CPUs, x86_64)", p)
        self.assertIn("(commit abc1234)", p)
        self.assertIn("date, machine and command from `mutate-subset.json`", p)
        self.assertIn("| 3 | 2 | 0 | 0 | 60.0 % | 90 % |", p)
        # by id, not in the file's order nor by time (zz came first and took 3 s)
        a = p.index("| `a-first-survivor` | `monitor/bode.cpp` | test_controller |")
        z = p.index("| `zz-last-survivor` | `plant/plant_node.cpp` | test_plant |")
        self.assertLess(a, z)
        self.assertNotIn("b-second", p.split("Survivors:")[1].split("mutants run")[0])  # killed: not a survivor
        self.assertIn("5 mutants run, 3 to 395 s each (median 12 s).", p)

    def test_cnf_table_i_puts_ours_beside_the_papers_with_the_improvement_computed_from_ours(self):
        # (5.7 - 3.7) / 5.7 = 35.09 %
        self.assertIn("| 100 µm | 5.70 / 5.6 ms | 3.70 / 3.7 ms | 35.1 / 34 % | 0.0576 / 0.0845 |", self.page["papers.md"])

    def test_loop_runs_of_one_date_and_machine_are_one_table_a_row_each_with_its_command(self):
        p = self.page["loop.md"]
        self.assertEqual(p.count("### 2026-12-19 · testbox (2 CPUs, x86_64)"), 1)
        self.assertIn("`data/loop-demo.json`, `data/loop-unstable.json`", p)
        self.assertIn("| `demo` (pd_lead, skeleton_double_integrator) | `./servo loop config/scenarios/demo.yaml` | 534 | "
                      "29.2 at 534 | 7.67 at 1022 | 7.71 at 678 | 6.03 | 1 | 0.75045 |", p)
        self.assertIn("| `unstable_case` (smc, ieej_v1) | `./servo loop unstable.yaml` | 1200 | -12.3 at 1200 | none | "
                      "25.5 at 1300 | 20 | 2 | 1.0123 (UNSTABLE) |", p)
        self.assertIn("| [The loops' frequency response](loop.md) | `loop*.json` | 2 |", self.page["README.md"])


class Refusals(unittest.TestCase):
    def setUp(self):
        self.tmp = tempfile.mkdtemp(prefix="measurements_test_")
        self.data = os.path.join(self.tmp, "data")
        shutil.copytree(FIXTURES, self.data)

    def tearDown(self):
        shutil.rmtree(self.tmp)

    def test_a_field_in_neither_the_json_nor_the_sidecar_names_the_file_and_the_field(self):
        with open(os.path.join(self.data, "bench_rt.meta.json"), "w") as f:
            json.dump({"command": "./servo bench rt"}, f)
        r = run("--data", self.data, "--out", os.path.join(self.tmp, "out"))
        self.assertEqual(r.returncode, 2)
        self.assertIn("bench_rt.json: no 'machine'", r.stderr)
        self.assertIn("bench_rt.meta.json", r.stderr)
        self.assertFalse(os.path.exists(os.path.join(self.tmp, "out")))  # nothing half-written

    def test_a_file_of_unknown_kind_is_refused(self):
        with open(os.path.join(self.data, "summary.json"), "w") as f:
            f.write("{}")
        r = run("--data", self.data, "--out", os.path.join(self.tmp, "out"))
        self.assertEqual(r.returncode, 2)
        self.assertIn("summary.json: unknown kind", r.stderr)

    def test_a_file_of_the_wrong_shape_names_the_file(self):
        with open(os.path.join(self.data, "mutate-subset.json"), "w") as f:
            json.dump({"date": "d", "machine": "m", "command": "c", "killed": 1}, f)
        r = run("--data", self.data, "--out", os.path.join(self.tmp, "out"))
        self.assertEqual(r.returncode, 2)
        self.assertIn("mutate-subset.json", r.stderr)
        self.assertIn("'survived'", r.stderr)

    def test_check_passes_on_fresh_pages_and_fails_naming_a_page_that_drifted_or_is_missing(self):
        out = os.path.join(self.tmp, "out")
        self.assertEqual(run("--data", self.data, "--out", out).returncode, 0)
        self.assertEqual(run("--data", self.data, "--out", out, "--check").returncode, 0)
        page = os.path.join(out, "bench_rt.md")
        with open(page, encoding="utf-8") as f:
            text = f.read()
        with open(page, "w", encoding="utf-8") as f:
            f.write(text.replace("0.11 % overrun", "0.10 % overrun"))
        r = run("--data", self.data, "--out", out, "--check")
        self.assertEqual(r.returncode, 1)
        self.assertIn("bench_rt.md differs", r.stderr)
        self.assertIn("-" + "| 5 kHz", r.stderr)
        os.remove(os.path.join(out, "demo.md"))
        r = run("--data", self.data, "--out", out, "--check")
        self.assertIn("demo.md: missing", r.stderr)
        # a new JSON without regenerating: the committed index no longer counts the runs
        self.assertEqual(run("--data", self.data, "--out", out).returncode, 0)
        shutil.copy(os.path.join(self.data, "demo.json"), os.path.join(self.data, "demo-second.json"))
        shutil.copy(os.path.join(self.data, "demo.meta.json"), os.path.join(self.data, "demo-second.meta.json"))
        self.assertEqual(run("--data", self.data, "--out", out, "--check").returncode, 1)


if __name__ == "__main__":
    unittest.main(verbosity=2)
