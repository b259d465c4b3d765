#!/usr/bin/python3
"""calibrate_model (src/tools_ros/calibrate_model.cpp) on bags written here, as a user runs it.

The bags hold a flight of the filter model itself (filter_model.h's equations with known constants, REP 103,
commands acting 30 ms after cmd_vel is published), written as the driver publishes it: ardrone_nav/Navdata at
200 Hz in ardrone_autonomy's units (degrees, mm, mm/s, the sonar held at 25 Hz, state 3 = flying) and
geometry_msgs/Twist on cmd_vel at 100 Hz. Checked: the constants in the YAML, the YAML loaded by the
StateEstimator nodelet, ardrone_autonomy/Navdata bags, and every refusal (exit status and the message).
"""
import math
import os
import random
import subprocess
import tempfile
import time
import unittest

import genpy
import rosbag
import rospy
import rostest
import yaml
from catkin.find_in_workspaces import find_in_workspaces
from dynamic_reconfigure.msg import Config
from geometry_msgs.msg import Twist
from std_msgs.msg import String

from ardrone_nav.msg import Navdata

from autonomy_navdata import autonomy_navdata_class

TRUTH = {'c1': 0.5, 'c2': 18.0, 'c3': 6.0, 'c4': 11.0, 'c5': 12.0, 'c6': 90.0, 'c7': 3.0, 'c8': 0.6}
DELAY = 0.03
T0 = 1000.0
DEG = math.pi / 180.0



def tool():
    found = find_in_workspaces(['libexec'], project='ardrone_nav', path='calibrate_model', first_match_only=True)
    if not found:
        raise RuntimeError('calibrate_model is not built (no devel/lib/ardrone_nav/calibrate_model)')
    return found[0]


def wrap(a):
    return math.atan2(math.sin(a), math.cos(a))


def model_flight(duration, yaw_commands=True, seed=3):
    """(t, state, u) samples at 5 ms of the model flying random steps; u is what was published at t."""
    rng = random.Random(seed)
    c = TRUTH
    x = dict(x=0.0, y=0.0, z=1.2, vx=0.0, vy=0.0, vz=0.0, roll=0.0, pitch=0.0, yaw=0.4, r=0.0)
    until = [0.0] * 4
    value = [0.0] * 4
    sent = []  # (t, u)
    out = []
    fine = 0.001
    acting = (0.0, 0.0, 0.0, 0.0)
    k_sent = 0
    steps = int(round(duration / fine))
    for step in range(steps):
        t = step * fine
        if step % 10 == 0:  # cmd_vel every 10 ms
            cy, sy = math.cos(x['yaw']), math.sin(x['yaw'])
            fwd = cy * x['vx'] + sy * x['vy']
            left = -sy * x['vx'] + cy * x['vy']
            for a in range(4):
                if t < until[a]:
                    continue
                until[a] = t + rng.uniform(0.3, 1.5)
                sign = 1.0 if rng.random() < 0.5 else -1.0
                if a == 0 and abs(fwd) > 1.0:
                    sign = -1.0 if fwd > 0 else 1.0
                if a == 1 and abs(left) > 1.0:
                    sign = -1.0 if left > 0 else 1.0
                if a == 3:
                    sign = -1.0 if x['z'] > 2.0 else (1.0 if x['z'] < 0.8 else sign)
                off = rng.random() < 0.25 or (a == 2 and not yaw_commands)
                value[a] = 0.0 if off else sign * rng.uniform(0.15, 0.6)
            sent.append((t, tuple(value)))
        while k_sent < len(sent) and sent[k_sent][0] + DELAY <= t + 1e-9:
            acting = sent[k_sent][1]
            k_sent += 1
        if step % 5 == 0:
            out.append((t, dict(x), sent[-1][1]))
        ux, uy, uyaw, uz = acting
        roll_t = -c['c4'] * DEG * max(-1.0, min(1.0, uy))
        pitch_t = c['c4'] * DEG * max(-1.0, min(1.0, ux))
        r_t = c['c6'] * DEG * uyaw
        vz_t = c['c8'] * uz
        sr, cr = math.sin(x['roll']), math.cos(x['roll'])
        sp = math.sin(x['pitch'])
        syw, cyw = math.sin(x['yaw']), math.cos(x['yaw'])
        r13 = cyw * sp * cr + syw * sr
        r23 = syw * sp * cr - cyw * sr
        ax = c['c1'] * (c['c2'] * r13 - x['vx'])
        ay = c['c1'] * (c['c2'] * r23 - x['vy'])
        az = c['c7'] * (vz_t - x['vz'])
        ar = c['c5'] * (r_t - x['r'])
        x['x'] += fine * x['vx']
        x['y'] += fine * x['vy']
        x['z'] += fine * x['vz']
        x['vx'] += fine * ax
        x['vy'] += fine * ay
        x['vz'] += fine * az
        x['roll'] += fine * c['c3'] * (roll_t - x['roll'])
        x['pitch'] += fine * c['c3'] * (pitch_t - x['pitch'])
        x['yaw'] += fine * x['r']
        x['r'] += fine * ar
    return out


def navdata_message(cls, t, s, sonar, rng):
    m = cls()
    m.header.stamp = genpy.Time.from_sec(T0 + t)
    m.header.frame_id = 'ardrone_base_link'
    m.state = 3  # flying
    m.batteryPercent = 80.0
    # ardrone_autonomy's ROS body frame: rotX = roll, rotY = pitch, rotZ = yaw (degrees), heading-frame velocity
    # x forward, y left (mm/s), altd in mm.
    m.rotX = (s['roll'] + rng.gauss(0.0, 0.1 * DEG)) / DEG
    m.rotY = (s['pitch'] + rng.gauss(0.0, 0.1 * DEG)) / DEG
    m.rotZ = wrap(s['yaw'] - 1.0) / DEG
    cy, sy = math.cos(s['yaw']), math.sin(s['yaw'])
    m.vx = 1000.0 * (cy * s['vx'] + sy * s['vy'] + rng.gauss(0.0, 0.02))
    m.vy = 1000.0 * (-sy * s['vx'] + cy * s['vy'] + rng.gauss(0.0, 0.02))
    m.vz = 1000.0 * s['vz']
    m.altd = int(round(1000.0 * sonar))
    return m


def write_bag(path, duration, cls=Navdata, yaw_commands=True, navdata_topic='/ardrone/navdata',
              cmd_topic='/cmd_vel', with_commands=True, seed=3):
    rng = random.Random(seed + 8)
    sonar = 0.0
    with rosbag.Bag(path, 'w') as bag:
        for i, (t, s, u) in enumerate(model_flight(duration, yaw_commands, seed)):
            if i % 8 == 0:
                sonar = s['z'] + rng.gauss(0.0, 0.005)  # 25 Hz, held
            stamp = genpy.Time.from_sec(T0 + t)
            bag.write(navdata_topic, navdata_message(cls, t, s, sonar, rng), stamp)
            if with_commands and i % 2 == 0:
                tw = Twist()
                tw.linear.x, tw.linear.y, tw.angular.z, tw.linear.z = u
                bag.write(cmd_topic, tw, stamp)


class CalibrateModel(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.dir = tempfile.mkdtemp(prefix='calibrate_model_')
        cls.good = os.path.join(cls.dir, 'flight.bag')
        write_bag(cls.good, 60.0)

    def run_tool(self, *args):
        return subprocess.run([tool()] + list(args), capture_output=True, text=True, timeout=60)

    def path(self, name):
        return os.path.join(self.dir, name)

    def check_constants(self, values, tolerance=0.05):
        for name, truth in TRUTH.items():
            self.assertIn(name, values)
            self.assertAlmostEqual(values[name], truth, delta=tolerance * truth, msg=name)

    def test_fits_the_constants_and_writes_parameters(self):
        out = self.path('fitted.yaml')
        result = self.run_tool(self.good, '--yaml', out)
        self.assertEqual(result.returncode, 0, result.stdout + result.stderr)
        for word in ('horizontal (c1, c2)', 'vertical (c7, c8)', 'score ratio fitted / defaults', 'wrote'):
            self.assertIn(word, result.stdout)
        with open(out) as f:
            values = yaml.safe_load(f)
        self.check_constants(values)
        self.assertEqual(values['tilt_command_clamp'], 1.0)
        self.assertEqual(values['descent_factor'], 1.0)
        self.assertLessEqual(set(values), set(TRUTH) | {'tilt_command_clamp', 'descent_factor'})

    def test_the_state_estimator_loads_the_yaml(self):
        out = self.path('load.yaml')
        self.assertEqual(self.run_tool(self.good, '--yaml', out).returncode, 0)
        with open(out) as f:
            values = yaml.safe_load(f)
        for name, value in values.items():
            rospy.set_param('/calib_estimator/' + name, value)
        configs = []
        rospy.Subscriber('/calib_estimator/parameter_updates', Config, configs.append)
        proc = subprocess.Popen(['/usr/lib/nodelet/nodelet', 'standalone', 'ardrone_nav/StateEstimator',
                                 '__name:=calib_estimator'], stdout=subprocess.PIPE, stderr=subprocess.STDOUT)
        try:
            deadline = time.time() + 20.0
            while not configs and time.time() < deadline and proc.poll() is None:
                time.sleep(0.1)
            self.assertIsNone(proc.poll(), 'the StateEstimator nodelet exited with these parameters')
            self.assertTrue(configs, 'no dynamic_reconfigure configuration from the StateEstimator')
            doubles = {d.name: d.value for d in configs[-1].doubles}
            for name in TRUTH:
                self.assertAlmostEqual(doubles[name], values[name], places=4, msg=name)
        finally:
            proc.terminate()
            proc.wait(timeout=10)

    def test_validates_on_another_flight(self):
        other = self.path('other.bag')
        write_bag(other, 30.0, seed=4)
        out = self.path('validated.yaml')
        result = self.run_tool(self.good, '--validate', other, '--yaml', out)
        self.assertEqual(result.returncode, 0, result.stdout + result.stderr)
        self.assertIn('prediction error on %s' % self.good, result.stdout)
        self.assertIn('prediction error on %s' % other, result.stdout)
        with open(out) as f:
            text = f.read()
        self.assertIn(other, text)
        self.check_constants(yaml.safe_load(text))
        result = self.run_tool(self.good, '--validate', self.path('nothing.bag'))
        self.assertEqual(result.returncode, 1)
        self.assertIn('nothing.bag', result.stderr)

    def test_reads_ardrone_autonomy_navdata(self):
        bag = self.path('autonomy.bag')
        cls = autonomy_navdata_class()
        write_bag(bag, 40.0, cls=cls)
        out = self.path('autonomy.yaml')
        result = self.run_tool(bag, '--yaml', out)
        self.assertEqual(result.returncode, 0, result.stdout + result.stderr)
        with open(out) as f:
            self.check_constants(yaml.safe_load(f))

    def test_refuses_a_pair_without_excitation(self):
        bag = self.path('no_yaw.bag')
        write_bag(bag, 40.0, yaw_commands=False)
        out = self.path('no_yaw.yaml')
        result = self.run_tool(bag, '--yaml', out)
        self.assertEqual(result.returncode, 1, result.stdout + result.stderr)
        self.assertIn('yaw (c5, c6): not excited enough', result.stderr)
        self.assertIn('angular.z', result.stderr)
        self.assertFalse(os.path.exists(out))
        # --allow-partial writes the three other pairs.
        result = self.run_tool(bag, '--yaml', out, '--allow-partial')
        self.assertEqual(result.returncode, 0, result.stdout + result.stderr)
        with open(out) as f:
            values = yaml.safe_load(f)
        self.assertNotIn('c5', values)
        self.assertNotIn('c6', values)
        self.assertAlmostEqual(values['c3'], TRUTH['c3'], delta=0.05 * TRUTH['c3'])

    def test_topics_named_by_the_user(self):
        bag = self.path('renamed.bag')
        write_bag(bag, 20.0, navdata_topic='/drone1/ardrone/navdata', cmd_topic='/drone1/cmd_vel')
        result = self.run_tool(bag)
        self.assertEqual(result.returncode, 1)
        self.assertIn('no navdata topic /ardrone/navdata', result.stderr)
        self.assertIn('/drone1/ardrone/navdata (ardrone_nav/Navdata)', result.stderr)
        result = self.run_tool(bag, '--navdata-topic', 'drone1/ardrone/navdata')
        self.assertEqual(result.returncode, 1)
        self.assertIn('no command topic /cmd_vel', result.stderr)
        result = self.run_tool(bag, '--navdata-topic', '/drone1/ardrone/navdata', '--cmd-topic', '/drone1/cmd_vel')
        self.assertEqual(result.returncode, 0, result.stdout + result.stderr)

    def test_bad_input_is_reported(self):
        # Not a bag.
        result = self.run_tool(self.path('missing.bag'))
        self.assertEqual(result.returncode, 1)
        self.assertIn('cannot read', result.stderr)
        self.assertIn('missing.bag', result.stderr)
        # An empty bag.
        empty = self.path('empty.bag')
        with rosbag.Bag(empty, 'w'):
            pass
        result = self.run_tool(empty)
        self.assertEqual(result.returncode, 1)
        self.assertIn('the bag is empty', result.stderr)
        # A navdata topic of the wrong type.
        wrong = self.path('wrong.bag')
        with rosbag.Bag(wrong, 'w') as bag:
            bag.write('/ardrone/navdata', String(data='x'), genpy.Time(T0))
            bag.write('/cmd_vel', Twist(), genpy.Time(T0))
        result = self.run_tool(wrong)
        self.assertEqual(result.returncode, 1)
        self.assertIn('std_msgs/String', result.stderr)
        # Too short a flight.
        short = self.path('short.bag')
        write_bag(short, 1.0)
        result = self.run_tool(short)
        self.assertEqual(result.returncode, 1)
        self.assertIn('too few samples', result.stderr)
        # Usage.
        self.assertEqual(self.run_tool().returncode, 2)
        self.assertEqual(self.run_tool(self.good, '--delay', 'soon').returncode, 2)


if __name__ == '__main__':
    rospy.init_node('test_calibrate_model', anonymous=True)
    rostest.rosrun('ardrone_nav', 'calibrate_model', CalibrateModel)
