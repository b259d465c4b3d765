#!/usr/bin/python3
"""scripts/experiments' measurements on flights made up here with known answers, and its command line.

The closed-loop form runs as ctest experiments_quick (two simulated flights against the paper's numbers); this test
checks the arithmetic behind every figure on synthetic run directories (summary.json and TUM files written
as scripts/run writes them), the plans' tags that the actions and figures find their commands by, and that
mission_runner's --action and the experiments' options are refused with a message naming what is wrong.

Usage: test_experiments.py --source-dir DIR [unittest options]
"""
import argparse
import importlib.machinery
import importlib.util
import json
import math
import os
import subprocess
import sys
import tempfile
import unittest

SOURCE = None


def load_script(name):
    path = os.path.join(SOURCE, "scripts", name)
    loader = importlib.machinery.SourceFileLoader(name.replace("-", "_"), path)
    spec = importlib.util.spec_from_loader(loader.name, loader)
    module = importlib.util.module_from_spec(spec)
    loader.exec_module(module)
    return module


def write_flight(directory, plan_name, commands, waypoints, truth, predicted=(), actions=(), extra=None):
    """A run directory as scripts/run leaves it: t0 = 100 s; times in summary.json are relative to it, the TUM
    files absolute."""
    os.makedirs(directory, exist_ok=True)
    t0 = 100.0
    summary = {"t0": t0, "commands": commands, "waypoints": waypoints, "actions": list(actions), "vision": {},
               "drift": {}, "landing_error": None, "sim": {}, "estimator": {"c7": 6.774}, "outcome": "landed",
               "run": {"commit": "test"}, "problems": []}
    summary.update(extra or {})
    with open(os.path.join(directory, "summary.json"), "w") as f:
        json.dump(summary, f)
    for name, rows in (("ground_truth_map.tum", truth), ("predicted.tum", predicted), ("estimate.tum", truth)):
        with open(os.path.join(directory, name), "w") as f:
            f.write("# test\n")
            for t, x, y, z in rows:
                f.write("%.4f %.6f %.6f %.6f 0 0 0 1\n" % (t + t0, x, y, z))
    return os.path.join(SOURCE, "flightplans", "experiments", plan_name)


class Plans(unittest.TestCase):
    def test_every_tag_an_experiment_uses_is_in_its_plan(self):
        ex = load_script("experiments")
        for name in ex.FULL + ex.QUICK:
            for variant, plan, launch, actions, model in ex.variants(name, name in ex.QUICK):
                path = os.path.normpath(os.path.join(ex.PLANS, plan))
                self.assertTrue(os.path.isfile(path), path)
                for tag, _, _ in actions:
                    self.assertGreater(ex.tagged_ordinal(path, tag), 0)
        hold = os.path.join(ex.PLANS, "hold.plan")
        self.assertEqual(ex.tagged_ordinal(hold, "hold"), 7)  # autoInit, 3 settings, goto, setStayTime, goto
        with self.assertRaises(KeyError):
            ex.tagged_ordinal(hold, "nothing")

    def test_the_delay_flights_split_the_round_trip(self):
        ex = load_script("experiments")
        args = dict(a.split(":=") for a in ex.delay_args(500))
        self.assertAlmostEqual(float(args["navdata_delay"]) + float(args["command_delay"]), 0.5)
        self.assertAlmostEqual(float(args["video_delay"]), 0.25 + ex.VIDEO_EXTRA_MS / 1e3)
        self.assertEqual(len(ex.variants("delay", False)), 2 * 2 * len(ex.ROUND_TRIPS_MS))


class Figures(unittest.TestCase):
    def setUp(self):
        self.ex = load_script("experiments")
        self.tmp = tempfile.mkdtemp(prefix="experiments_test_")

    def test_hold_rmse_maximum_spectrum_and_growth(self):
        # 30 s hold at (0, 0, 1): a 0.5 Hz circle of 3 cm radius plus 1 cm up: RMSE sqrt(0.03^2 + 0.01^2).
        truth = [(t / 200.0, 0.03 * math.cos(math.pi * t / 200.0), 0.03 * math.sin(math.pi * t / 200.0), 1.01)
                 for t in range(0, 200 * 40)]
        plan = write_flight(os.path.join(self.tmp, "hold"), "hold.plan",
                            [{"command": "hold.plan:9:1: goto 0 0 1 0", "start": 5.0, "duration": 33.0}],
                            [{"command": "hold.plan:9:1: goto 0 0 1 0", "time": 38.0, "stay_seconds": 30.0,
                              "target": [0, 0, 1]}], truth)
        f = self.ex.Flight(os.path.join(self.tmp, "hold"), plan, 0)
        h = self.ex.hold_figures(f, "hold")
        self.assertAlmostEqual(h["rmse"], math.hypot(0.03, 0.01), places=4)
        self.assertAlmostEqual(h["rmse_vertical"], 0.01, places=4)
        self.assertAlmostEqual(h["max"], math.hypot(0.03, 0.01), places=4)
        self.assertAlmostEqual(h["peak_frequency"], 0.5, delta=0.05)
        self.assertFalse(h["growing"])
        # the same with an amplitude that triples over the hold: growing
        grow = [(t, x * (1 + 2 * max(0.0, t - 8.0) / 30.0) * 3, y * (1 + 2 * max(0.0, t - 8.0) / 30.0) * 3, z)
                for t, x, y, z in truth]
        write_flight(os.path.join(self.tmp, "grow"), "hold.plan",
                     [{"command": "hold.plan:9:1: goto 0 0 1 0", "start": 5.0, "duration": 33.0}],
                     [{"command": "hold.plan:9:1: goto 0 0 1 0", "time": 38.0, "stay_seconds": 30.0,
                       "target": [0, 0, 1]}], grow)
        self.assertTrue(self.ex.hold_figures(self.ex.Flight(os.path.join(self.tmp, "grow"), plan, 0), "hold")["growing"])

    def test_push_return_time_and_overshoot(self):
        # Pushed at 20 s to 0.8 m left, linearly back by 22 s, 5 cm beyond the target until 23 s, then on target.
        def y(t):
            s = t - 20.0
            if s < 0:
                return 0.0
            if s < 1.0:
                return 0.8 * s
            if s < 2.0:
                return 0.8 - 0.85 * (s - 1.0)
            if s < 3.0:
                return -0.05
            return 0.0
        truth = [(k / 200.0, 0.0, y(k / 200.0), 1.0) for k in range(0, 200 * 40)]
        plan = write_flight(os.path.join(self.tmp, "push"), "push.plan",
                            [{"command": "push.plan:12:1: goto 0 0 1 0", "start": 10.0, "duration": 30.0}],
                            [{"command": "push.plan:12:1: goto 0 0 1 0", "time": 40.0, "stay_seconds": 30.0,
                              "target": [0, 0, 1]}], truth,
                            actions=[{"action": "8+10:push 0 1 1", "t": 20.0, "end": 21.0}])
        r = self.ex.push_figures(self.ex.Flight(os.path.join(self.tmp, "push"), plan, 0))
        self.assertAlmostEqual(r["max_displacement"], 0.8, places=2)
        self.assertAlmostEqual(r["max_at"], 1.0, places=2)
        # within 0.10 m from s = 1 + 0.7/0.85 = 1.82 s on, and it stays there
        self.assertAlmostEqual(r["return_time"], 1.0 + 0.7 / 0.85, delta=0.01)
        self.assertAlmostEqual(r["overshoot"], 0.05, places=3)

    def test_blind_prediction_error_and_the_gaps_own_share(self):
        # At 1 m/s along x; the predictions carry a constant 10 cm offset in y, and the last one in the gap
        # has 2 cm more along x: error at the end sqrt(0.1^2 + 0.02^2), the gap's own share 2 cm.
        truth = [(k / 200.0, 1.0 * k / 200.0, 0.0, 1.0) for k in range(0, 200 * 20)]
        pred = []
        for k in range(0, 100 * 20):
            t = k / 100.0
            extra = 0.02 if 10.0 <= t <= 10.125 else 0.0
            if 10.0 <= t < 10.12:
                extra = 0.0
            pred.append((t, t + extra, 0.1, 1.0))
        plan = write_flight(os.path.join(self.tmp, "blind"), "blind.plan", [], [], truth, predicted=pred,
                            actions=[{"action": "6+1.2:blackout 0.125", "t": 10.0, "end": 10.125}])
        r = self.ex.blind_figures(self.ex.Flight(os.path.join(self.tmp, "blind"), plan, 0))
        g = r["gaps"][0]
        self.assertAlmostEqual(g["speed"], 1.0, places=3)
        self.assertAlmostEqual(g["predicted_at"], 0.12, places=3)
        self.assertAlmostEqual(g["error_at_end"], math.hypot(0.1, 0.02), places=3)
        self.assertAlmostEqual(g["error_before"], 0.1, places=3)
        self.assertAlmostEqual(g["displacement_error"], 0.02, places=3)


class CommandLine(unittest.TestCase):
    def run_script(self, *args):
        return subprocess.run([sys.executable, os.path.join(SOURCE, "scripts", "experiments")] + list(args),
                              capture_output=True, text=True, timeout=60)

    def test_unknown_experiments_and_bad_options_are_refused(self):
        for args, words in ((["nonsense"], "unknown experiment nonsense"),
                            (["--runs", "0"], "--runs must be 1..20"),
                            (["--runs-of", "delay=x"], "--runs-of wants NAME=N"),
                            (["--quick", "hold-indoors"], "unknown experiment hold-indoors")):
            r = self.run_script(*args)
            self.assertEqual(r.returncode, 2, args)
            self.assertIn(words, r.stderr, args)

    def test_list_names_every_flight_without_flying(self):
        r = self.run_script("--list", "delay")
        self.assertEqual(r.returncode, 0, r.stderr)
        self.assertEqual(len(r.stdout.strip().splitlines()), 24)
        self.assertIn("hold-rt500-off", r.stdout)

    def test_mission_runner_actions(self):
        mr = load_script("mission_runner")
        a = mr.parse_action("8+10:push 0 1 1")
        self.assertEqual((a["command"], a["delay"], a["what"], a["args"]), (8, 10.0, "push", [0.0, 1.0, 1.0]))
        self.assertEqual(mr.parse_action("6+1.2:blackout 0.125")["args"], [0.125])
        for bad, words in (("push 0 1 1", "expected N+S:"), ("8+10:push 0 1", "push takes 3"),
                           ("0+1:cover 2", "commands count from 1"), ("3+1:cover nan", "finite"),
                           ("3+1:cover x", "must be numbers"), ("3+1:jump 1", "expected N+S:")):
            with self.assertRaises(ValueError) as e:
                mr.parse_action(bad)
            self.assertIn(words, str(e.exception), bad)


if __name__ == "__main__":
    parser = argparse.ArgumentParser()
    parser.add_argument("--source-dir", required=True)
    args, rest = parser.parse_known_args()
    SOURCE = os.path.abspath(args.source_dir)
    unittest.main(argv=[sys.argv[0]] + rest, verbosity=2)
