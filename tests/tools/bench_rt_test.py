#!/usr/bin/env python3
"""tools/bench_rt's placements of the trio: every scenario it launches (the LCM placement and each wake-up
strategy, made from a 26.4 kHz scenario whose realtime section includes config/realtime/ieej_26k4.yaml) is
one the scenario loader takes, so no cell of the bench fails before it measures. `servo sim` loads each
variant (the whole scenario, realtime section included) and runs one millisecond of it.

Usage: bench_rt_test.py HDDSERVO_SIM"""
import importlib.machinery
import importlib.util
import os
import shutil
import subprocess
import sys
import tempfile
import unittest

import yaml

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
loader = importlib.machinery.SourceFileLoader("bench_rt", os.path.join(ROOT, "tools", "bench_rt"))
spec = importlib.util.spec_from_loader("bench_rt", loader)
bench_rt = importlib.util.module_from_spec(spec)
loader.exec_module(bench_rt)
SIM = None
SCENARIO = os.path.join(ROOT, "config", "scenarios", "ieej_follow.yaml")


class Placements(unittest.TestCase):
    def setUp(self):
        self.tmp = tempfile.mkdtemp(prefix="bench_rt_test_")

    def tearDown(self):
        shutil.rmtree(self.tmp)

    def loads(self, overrides, name):
        path = bench_rt.scenario_variant(SCENARIO, overrides, self.tmp, name)
        r = subprocess.run([SIM, path, "--duration", "0.001", "--out", os.path.join(self.tmp, "sim_" + name)],
                           capture_output=True, text=True)
        self.assertEqual(r.returncode, 0, f"{name}: {r.stderr[-400:]}")
        with open(path) as f:
            return yaml.safe_load(f)["realtime"]

    def test_the_scenario_includes_the_realtime_file_the_variants_must_resolve(self):
        with open(SCENARIO) as f:
            self.assertEqual(yaml.safe_load(f)["realtime"]["include"], "../realtime/ieej_26k4.yaml")

    def test_the_lcm_placement_loads_with_the_controller_on_cpu_0_and_no_shield(self):
        rt = self.loads(bench_rt.LCM_PLACEMENT, "lcm_placement")
        self.assertEqual(rt["controller"], {"priority": 79, "cpu": 0})
        self.assertIsNone(rt["shield"])  # unsets the included file's shield: true
        self.assertIsNone(rt["plant_clock"])  # and its plant_clock: spin
        self.assertEqual(rt["include"], os.path.join(ROOT, "config", "realtime", "ieej_26k4.yaml"))

    def test_every_wake_up_strategy_loads(self):
        for k, (name, (_, trio_rt)) in enumerate(bench_rt.STRATEGIES.items()):
            with self.subTest(strategy=name):
                self.loads(trio_rt, f"strategy{k}")


if __name__ == "__main__":
    if len(sys.argv) < 2:
        print(__doc__.strip().splitlines()[-1], file=sys.stderr)
        sys.exit(2)
    SIM = sys.argv.pop(1)
    unittest.main(verbosity=2)
