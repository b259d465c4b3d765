#!/usr/bin/python3
"""scripts/convert_ardrone_autonomy_bag on a bag written with ardrone_autonomy's own Navdata type.

The type is generated here from a copy of ardrone_autonomy's definition (genpy's dynamic generation, as rosbag
does when it reads a bag), so the test needs no ardrone_autonomy installation, and neither does the tool.
"""
import os
import subprocess
import sys
import tempfile
import unittest

import genpy
import rosbag
import rospkg
import rostest
from std_msgs.msg import String

from ardrone_nav.msg import Navdata

from autonomy_navdata import autonomy_navdata_class


TOOL = os.path.join(rospkg.RosPack().get_path('ardrone_nav'), 'scripts', 'convert_ardrone_autonomy_bag')


def autonomy_class():
    return autonomy_navdata_class()


class ConvertBag(unittest.TestCase):
    def setUp(self):
        self.dir = tempfile.mkdtemp(prefix='convert_bag_')
        self.src = os.path.join(self.dir, 'autonomy.bag')
        self.dst = os.path.join(self.dir, 'nav.bag')
        cls = autonomy_class()
        with rosbag.Bag(self.src, 'w') as bag:
            for i in range(50):
                m = cls()
                m.header.stamp = genpy.Time(1000 + i // 200, (i % 200) * 5000000)
                m.header.frame_id = 'ardrone_base_link'
                m.batteryPercent = 87.0
                m.state = 4
                m.magX, m.magY, m.magZ = -120, 35, 410
                m.pressure, m.temp = 101325, 215
                m.rotX, m.rotY, m.rotZ = 1.5, -2.25, 90.0 - i
                m.altd = 1200 + i
                m.vx, m.vy, m.vz = 250.0, -40.0, 10.0
                m.ax, m.ay, m.az = 0.01, -0.02, 1.0
                m.motor1, m.motor2, m.motor3, m.motor4 = 100, 101, 102, 103
                m.tags_count = 1
                m.tags_type, m.tags_xc, m.tags_yc = [3], [500], [400]
                m.tags_width, m.tags_height = [80], [60]
                m.tags_orientation, m.tags_distance = [12.5], [150.0]
                # The drone clock wraps at 2048 s: the last messages come after the turn.
                m.tm = float((2047 * 1000000 + 990000 + i * 5000) % (2048 * 1000000))
                bag.write('/ardrone/navdata', m, m.header.stamp)
            bag.write('/note', String(data='kept as it was'), genpy.Time(1001, 0))

    def run_tool(self, *args):
        return subprocess.run([sys.executable, TOOL] + list(args), capture_output=True, text=True)

    def test_converts_navdata_and_copies_the_rest(self):
        result = self.run_tool(self.src, self.dst)
        self.assertEqual(result.returncode, 0, result.stderr)
        self.assertIn('50 ardrone_autonomy/Navdata converted', result.stdout)
        with rosbag.Bag(self.dst) as bag:
            types = {t: i.msg_type for t, i in bag.get_type_and_topic_info().topics.items()}
            self.assertEqual(types['/ardrone/navdata'], 'ardrone_nav/Navdata')
            self.assertEqual(types['/note'], 'std_msgs/String')
            navdata = [m for _, m, _ in bag.read_messages(topics=['/ardrone/navdata'])]
            notes = [m for _, m, _ in bag.read_messages(topics=['/note'])]
        self.assertEqual(len(navdata), 50)
        self.assertEqual(notes[0].data, 'kept as it was')
        first = navdata[0]
        self.assertEqual(first._type, Navdata._type)
        self.assertEqual(first.header.frame_id, 'ardrone_base_link')
        self.assertEqual(first.header.stamp, genpy.Time(1000, 0))
        self.assertAlmostEqual(first.batteryPercent, 87.0)
        self.assertEqual(first.state, 4)
        self.assertEqual((first.magX, first.magY, first.magZ), (-120, 35, 410))
        self.assertEqual((first.pressure, first.temp), (101325, 215))
        self.assertAlmostEqual(first.rotX, 1.5)
        self.assertAlmostEqual(first.rotY, -2.25)
        self.assertAlmostEqual(first.rotZ, 90.0)
        self.assertEqual(first.altd, 1200)
        self.assertAlmostEqual(first.vx, 250.0)
        self.assertAlmostEqual(first.vy, -40.0)
        self.assertAlmostEqual(first.az, 1.0, places=5)
        self.assertEqual((first.motor1, first.motor4), (100, 103))
        self.assertEqual(first.tags_count, 1)
        self.assertEqual(list(first.tags_xc), [500])
        self.assertAlmostEqual(first.tags_distance[0], 150.0)
        # Extras: the unwrapped drone clock from tm, the arrival from the stamp.
        self.assertEqual(first.arrival, first.header.stamp)
        self.assertFalse(first.stamped_from_drone_clock)
        times = [m.drone_time for m in navdata]
        self.assertAlmostEqual(times[0], 2047.99, delta=1e-3)
        for a, b in zip(times, times[1:]):
            self.assertAlmostEqual(b - a, 0.005, delta=1e-3)  # continuous across the 2048 s turn
        self.assertGreater(times[-1], 2048.0)

    def test_renames_topics(self):
        result = self.run_tool(self.src, self.dst, '--topic', '/ardrone/navdata:/drone1/ardrone/navdata')
        self.assertEqual(result.returncode, 0, result.stderr)
        with rosbag.Bag(self.dst) as bag:
            topics = bag.get_type_and_topic_info().topics
        self.assertIn('/drone1/ardrone/navdata', topics)
        self.assertNotIn('/ardrone/navdata', topics)

    def test_bad_input_is_reported(self):
        result = self.run_tool(os.path.join(self.dir, 'missing.bag'), self.dst)
        self.assertEqual(result.returncode, 1)
        self.assertIn('missing.bag', result.stderr)
        result = self.run_tool(self.src, self.src)
        self.assertEqual(result.returncode, 2)


if __name__ == '__main__':
    rostest.rosrun('ardrone_nav', 'convert_bag', ConvertBag)
