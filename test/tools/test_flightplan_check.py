#!/usr/bin/python3
"""flightplan_check run as a user would: every example plan in flightplans/ is valid and printed normalised in the
plan frame and in map; broken plans give every error as FILE:line:column: message and exit status 1.

Usage: test_flightplan_check.py --tool PATH --plans DIR [unittest options]
"""
import argparse
import glob
import os
import subprocess
import sys
import tempfile
import unittest

TOOL = None
PLANS = None


def run(*args):
    p = subprocess.run([TOOL, *args], capture_output=True, text=True, timeout=60)
    return p.returncode, p.stdout, p.stderr


def commands_in(path):
    """Lines that are commands (not blank, not comments), without repeat/end/include."""
    n = 0
    with open(path, newline='') as f:
        for line in f.read().splitlines():
            word = line.split('#', 1)[0].split()
            if word and word[0] not in ('repeat', 'end', 'include'):
                n += 1
    return n


class ExamplePlans(unittest.TestCase):
    def test_every_example_plan_is_valid(self):
        plans = sorted(glob.glob(os.path.join(PLANS, '**', '*.plan'), recursive=True))
        self.assertGreaterEqual(len(plans), 5)
        for plan in plans:
            with self.subTest(plan=os.path.relpath(plan, PLANS)):
                rc, out, err = run(plan)
                self.assertEqual(rc, 0, err)
                self.assertEqual(err, '')
                self.assertIn(plan + ': ok, ', out)

    def test_plans_without_blocks_print_one_line_per_command(self):
        for name in ('square.plan', 'figure.plan', 'tum_style.plan'):
            plan = os.path.join(PLANS, name)
            rc, out, _ = run(plan)
            self.assertEqual(rc, 0)
            listed = [l for l in out.splitlines() if l.startswith('  ')]
            self.assertEqual(len(listed), commands_in(plan), out)

    def test_square_in_plan_frame_and_map(self):
        rc, out, _ = run(os.path.join(PLANS, 'square.plan'))
        self.assertEqual(rc, 0)
        self.assertIn('goto 1 1 1 0', out)
        self.assertIn('map: target (1, -1, 1) m, yaw 0.0000 rad (0 deg)', out)  # 1 right, 1 forward
        self.assertIn('map: target (-1, 1, 1) m', out)

    def test_figure_yaw_converted(self):
        rc, out, _ = run(os.path.join(PLANS, 'figure.plan'))
        self.assertEqual(rc, 0)
        self.assertIn('goto 0.75 0.75 1.2 90', out)
        self.assertIn('yaw -1.5708 rad (-90 deg)', out)  # 90° clockwise = −π/2

    def test_tum_style_defaults_and_macros(self):
        rc, out, _ = run(os.path.join(PLANS, 'tum_style.plan'))
        self.assertEqual(rc, 0)
        self.assertIn('autoInit 500 800 4000 0.5', out)
        self.assertIn('setReference $POSE$', out)
        self.assertIn('target = reference + (1, -1, 1) m', out)

    def test_extensions_expand_repeat_and_include(self):
        rc, out, _ = run(os.path.join(PLANS, 'extensions.plan'))
        self.assertEqual(rc, 0)
        self.assertIn('ok, 19 commands', out)
        self.assertEqual(out.count('lib/square_corners.plan:3:1'), 2)
        self.assertIn('hover 2', out)
        self.assertIn('wait 1', out)

    def test_quiet(self):
        rc, out, _ = run('-q', os.path.join(PLANS, 'square.plan'))
        self.assertEqual(rc, 0)
        self.assertEqual(out.strip().splitlines(), [os.path.join(PLANS, 'square.plan') + ': ok, 11 commands'])


class BrokenPlans(unittest.TestCase):
    def setUp(self):
        self.dir = tempfile.TemporaryDirectory()

    def tearDown(self):
        self.dir.cleanup()

    def write(self, name, text):
        path = os.path.join(self.dir.name, name)
        with open(path, 'w', newline='') as f:
            f.write(text)
        return path

    def test_every_error_with_file_line_column(self):
        bad = self.write('bad.plan', 'takeoff\r\ngoto 1 2 3\r\n# fine\r\ngotoX 1 2 3 4\r\n'
                                     'goto 1 2 3 4 junk\r\nsetMaxControl 2\r\nland\r\n')
        rc, out, err = run(bad)
        self.assertEqual(rc, 1)
        self.assertEqual(err.splitlines(), [
            bad + ':2:11: goto needs 4 arguments (x y z yaw), got 3: missing yaw '
                  '(or give one macro: $POSE$, $REFERENCE$)',
            bad + ":4:1: unknown command 'gotoX' (did you mean 'goto'?)",
            bad + ":5:14: goto takes 4 arguments (x y z yaw): unexpected 'junk'",
            bad + ':6:15: setMaxControl: f 2 is outside [0, 1]',
        ])
        self.assertIn(bad + ': INVALID, 4 errors', out)
        self.assertNotIn('takeoff', out)  # nothing of an invalid plan is listed

    def test_one_bad_file_among_good_ones(self):
        bad = self.write('bad.plan', 'autoInit 500 800 4000 0.5 1\n')
        rc, out, err = run(os.path.join(PLANS, 'square.plan'), bad)
        self.assertEqual(rc, 1)
        self.assertIn('square.plan: ok, 11 commands', out)
        self.assertIn(bad + ":1:27: autoInit takes at most 4 arguments", err)

    def test_include_errors_and_cycles(self):
        self.write('b.plan', 'land\ninclude a.plan\n')
        a = self.write('a.plan', 'takeoff\ninclude b.plan\ninclude missing.plan\n')
        rc, _, err = run(a)
        self.assertEqual(rc, 1)
        lines = err.splitlines()
        self.assertEqual(len(lines), 2, err)
        self.assertTrue(lines[0].startswith(os.path.join(self.dir.name, 'b.plan') + ':2:9: include:'), lines[0])
        self.assertIn('cycle (a.plan -> b.plan -> a.plan)', lines[0])
        self.assertTrue(lines[1].startswith(a + ":3:9: include: cannot read '"), lines[1])

    def test_unreadable_file(self):
        missing = os.path.join(self.dir.name, 'nope.plan')
        rc, out, err = run(missing)
        self.assertEqual(rc, 1)
        self.assertIn(missing + ": cannot read '" + missing + "'", err)

    def test_usage(self):
        self.assertEqual(run()[0], 2)
        self.assertEqual(run('--frobnicate', 'x.plan')[0], 2)
        rc, out, _ = run('--help')
        self.assertEqual(rc, 0)
        self.assertIn('usage: flightplan_check', out)


if __name__ == '__main__':
    parser = argparse.ArgumentParser()
    parser.add_argument('--tool', required=True)
    parser.add_argument('--plans', required=True)
    args, rest = parser.parse_known_args()
    TOOL = os.path.abspath(args.tool)
    PLANS = os.path.abspath(args.plans)
    unittest.main(argv=[sys.argv[0]] + rest, verbosity=2)
