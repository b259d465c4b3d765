#!/usr/bin/python3
"""The launch files, checked as roslaunch reads them (ctest launch_files).

Every launch/*.launch passes roslaunch-check (roslaunch.rlutil.check_roslaunch: it parses, its
args resolve, every package, node type and package.xml dependency exists). Then sim.launch and ardrone.launch are
loaded with the arguments users give them (roslaunch's own loader, what `roslaunch --nodes` and `--dump-params`
print), and what they would start is compared with what docs/autopilot.md says: one manager with the three nodelets,
the simulator only in sim.launch, sim time only there, rviz only when asked for and with a config that exists and
shows the documented topics, every argument reaching its node. Last, the directories the launch files read from are
installed by CMakeLists.txt.

Runs in the devel space's environment (devel/env.sh): python3 test_launch_files.py --source-dir DIR
"""
import argparse
import glob
import os
import re
import sys
import tempfile
import unittest
import xml.etree.ElementTree as ET

import roslaunch.config
import roslaunch.rlutil
import yaml

SOURCE = None


def read(path):
    with open(path) as f:
        return f.read()


def load(name, *args):
    """The launch file's configuration with `args` ('name:=value'), as roslaunch would run it."""
    path = os.path.join(SOURCE, "launch", name)
    return roslaunch.config.load_config_default([(path, list(args))], None, verbose=False)


def nodes(config):
    return {n.name: n for n in config.nodes}


def params(config):
    return {k: p.value for k, p in config.params.items()}


def nodelet_types():
    root = ET.parse(os.path.join(SOURCE, "nodelet_plugins.xml")).getroot()
    return {c.get("name") for c in root.iter("class")}


class RoslaunchCheck(unittest.TestCase):
    def test_every_launch_file_passes_roslaunch_check(self):
        files = sorted(glob.glob(os.path.join(SOURCE, "launch", "*.launch")))
        self.assertTrue(any(f.endswith("sim.launch") for f in files))
        for f in files:
            with self.subTest(file=os.path.relpath(f, SOURCE)):
                error = roslaunch.rlutil.check_roslaunch(f)
                self.assertIsNone(error, "%s: %s" % (f, error))


class SimLaunch(unittest.TestCase):
    def test_simulator_and_the_four_nodelets_in_one_manager_on_sim_time(self):
        c = load("sim.launch")
        n = nodes(c)
        self.assertEqual(set(n), {"ardrone_sim", "ardrone_manager", "ardrone_driver", "tracker", "state_estimator",
                                  "ardrone_autopilot"})
        self.assertEqual((n["ardrone_sim"].package, n["ardrone_sim"].type), ("ardrone_nav", "ardrone_sim"))
        self.assertEqual(n["ardrone_manager"].args, "manager")
        types = nodelet_types()
        for name, nodelet in (("ardrone_driver", "ardrone_nav/Driver"), ("state_estimator", "ardrone_nav/StateEstimator"),
                              ("ardrone_autopilot", "ardrone_nav/Autopilot"), ("tracker", "ardrone_nav/Tracker")):
            self.assertEqual(n[name].args.split(), ["load", nodelet, "ardrone_manager"], name)
            self.assertIn(nodelet, types)
            if name != "tracker":  # a tracker that fails leaves the navdata-only stack flying
                self.assertTrue(n[name].required, name)
        self.assertTrue(n["ardrone_sim"].required)
        p = params(c)
        self.assertIs(p["/use_sim_time"], True)
        self.assertEqual(p["/ardrone_driver/drone_ip"], "127.0.0.1")
        for port in ("at_port", "navdata_port", "video_port"):
            self.assertEqual(p["/ardrone_driver/" + port], p["/ardrone_sim/" + port], port)
        self.assertTrue(os.path.isfile(p["/ardrone_sim/world"]))
        self.assertTrue(os.path.isdir(p["/ardrone_autopilot/plan_directory"]))
        # The tracker runs, so video is rendered and streamed, with the real camera's effects.
        self.assertIs(p["/ardrone_sim/video"], True)
        self.assertIs(p["/ardrone_driver/enable_video"], True)
        self.assertIs(p["/ardrone_sim/rolling_shutter"], True)
        self.assertIs(p["/ardrone_sim/motion_blur"], True)
        self.assertEqual(p["/tracker/init_mode"], "explicit")
        self.assertNotIn("/ardrone_sim/trajectory_file", p)  # the simulator's own default
        # Navdata only: no tracker, and no video rendered for nobody.
        c = load("sim.launch", "tracker:=false")
        self.assertNotIn("tracker", nodes(c))
        p = params(c)
        self.assertIs(p["/ardrone_sim/video"], False)
        self.assertIs(p["/ardrone_driver/enable_video"], False)

    def test_arguments_reach_the_simulator_and_the_stack(self):
        empty = os.path.join(SOURCE, "worlds", "empty.yaml")
        c = load("sim.launch", "world:=" + empty, "real_time_factor:=0.5", "navdata_delay:=0.1",
                 "navdata_jitter:=0.01", "command_delay:=0.05", "video_delay:=0.25", "navdata_loss:=0.01",
                 "outages:=20:1:navdata", "seed:=7", "plan:=square.plan", "at_port:=6556", "navdata_port:=6554",
                 "video_port:=6555", "trajectory_file:=/tmp/t.tum", "estimator_required:=false")
        p = params(c)
        expect = {"/ardrone_sim/world": empty, "/ardrone_sim/real_time_factor": 0.5, "/ardrone_sim/navdata_delay": 0.1,
                  "/ardrone_sim/navdata_jitter": 0.01, "/ardrone_sim/command_delay": 0.05,
                  "/ardrone_sim/video_delay": 0.25, "/ardrone_sim/navdata_loss": 0.01,
                  "/ardrone_sim/outages": "20:1:navdata", "/ardrone_sim/seed": 7,
                  "/ardrone_sim/trajectory_file": "/tmp/t.tum", "/ardrone_autopilot/plan": "square.plan",
                  "/ardrone_sim/navdata_port": 6554, "/ardrone_driver/navdata_port": 6554,
                  "/ardrone_driver/at_port": 6556, "/ardrone_driver/video_port": 6555}
        for k, v in expect.items():
            self.assertEqual(p[k], v, k)
        self.assertFalse(nodes(c)["state_estimator"].required)
        self.assertTrue(p["/state_estimator/delay_compensation"], "delay compensation is on by default")
        self.assertNotIn("/state_estimator/c7", p, "the estimator's own model unless model:= is given")

    def test_wind_model_and_delay_compensation_reach_their_nodes(self):
        model = os.path.join(SOURCE, "config", "sim_model.yaml")
        c = load("sim.launch", "wind_x:=1.0", "wind_y:=-0.5", "wind_gust_sigma:=0.5", "model:=" + model,
                 "delay_compensation:=false")
        p = params(c)
        self.assertEqual(p["/ardrone_sim/wind_x"], 1.0)
        self.assertEqual(p["/ardrone_sim/wind_y"], -0.5)
        self.assertEqual(p["/ardrone_sim/wind_gust_sigma"], 0.5)
        self.assertFalse(p["/state_estimator/delay_compensation"])
        fitted = yaml.safe_load(read(model))
        for k in ("c1", "c2", "c3", "c4", "c5", "c6", "c7", "c8"):
            self.assertEqual(p["/state_estimator/" + k], fitted[k], k)
        self.assertAlmostEqual(p["/state_estimator/c7"], 6.774)  # the simulator's climb-rate response, not 0.8

    def test_every_link_parameter_of_the_simulator_is_an_argument(self):
        # cfg/SimLink.cfg lists what can change on the link; each is also a sim.launch argument of the same name.
        cfg = read(os.path.join(SOURCE, "cfg", "SimLink.cfg"))
        link = re.findall(r'gen\.add\("(\w+)"', cfg)
        self.assertGreater(len(link), 5)
        launch = ET.parse(os.path.join(SOURCE, "launch", "sim.launch")).getroot()
        args = {a.get("name") for a in launch.iter("arg")}
        self.assertEqual(set(link) - args, set())

    def test_rviz_is_optional_and_shows_the_documented_topics(self):
        c = load("sim.launch", "rviz:=true")
        n = nodes(c)
        self.assertIn("rviz", n)
        self.assertEqual((n["rviz"].package, n["rviz"].type), ("rviz", "rviz"))
        config_file = n["rviz"].args.split()[-1]
        self.assertTrue(os.path.isfile(config_file), config_file)
        p = params(c)
        self.assertIs(p["/ardrone_sim/video"], True)  # the camera image is shown
        self.assertIs(p["/ardrone_driver/enable_video"], True)
        rviz = yaml.safe_load(read(config_file))
        manager = rviz["Visualization Manager"]
        self.assertEqual(manager["Global Options"]["Fixed Frame"], "map")
        displays = {d["Class"]: d for d in manager["Displays"]}
        topics = {d.get("Topic") or d.get("Marker Topic") or d.get("Image Topic") for d in manager["Displays"]}
        for topic in ("/estimator/path", "/estimator/odometry_only_path", "/sim/ground_truth", "/sim/ground_truth_path",
                      "/autopilot/target",
                      "/tracker/debug_image", "/tracker/map_points", "/tracker/keyframes", "/sim/world"):
            self.assertIn(topic, topics)
        self.assertIn("rviz/TF", displays)


class ArdroneLaunch(unittest.TestCase):
    def test_the_stack_against_a_real_drone_on_wall_time(self):
        c = load("ardrone.launch")
        n = nodes(c)
        self.assertEqual(set(n), {"ardrone_manager", "ardrone_driver", "tracker", "state_estimator", "ardrone_autopilot"})
        p = params(c)
        self.assertIs(p["/use_sim_time"], False)
        self.assertEqual(p["/ardrone_driver/drone_ip"], "192.168.1.1")
        self.assertEqual((p["/ardrone_driver/at_port"], p["/ardrone_driver/navdata_port"],
                          p["/ardrone_driver/video_port"]), (5556, 5554, 5555))
        self.assertIs(p["/ardrone_driver/enable_video"], True)
        for name in ("ardrone_driver", "state_estimator", "ardrone_autopilot"):
            self.assertTrue(n[name].required, name)

    def test_rviz_and_arguments(self):
        c = load("ardrone.launch", "rviz:=true", "drone_ip:=192.168.1.12", "outdoor:=true", "plan:=figure.plan")
        n = nodes(c)
        self.assertIn("rviz", n)
        p = params(c)
        self.assertEqual(p["/ardrone_driver/drone_ip"], "192.168.1.12")
        self.assertIs(p["/ardrone_driver/outdoor"], True)
        self.assertEqual(p["/ardrone_autopilot/plan"], "figure.plan")


class Installed(unittest.TestCase):
    def test_the_directories_the_launch_files_read_are_installed(self):
        used = set()
        for f in glob.glob(os.path.join(SOURCE, "launch", "*.launch")):
            used |= set(re.findall(r"\$\(find ardrone_nav\)/(\w+)\b", read(f)))
        self.assertTrue({"launch", "rviz", "worlds", "flightplans"} <= used, used)
        cmake = read(os.path.join(SOURCE, "CMakeLists.txt"))
        installed = set()
        for m in re.finditer(r"install\(DIRECTORY ([^)]*?) DESTINATION \$\{CATKIN_PACKAGE_SHARE_DESTINATION\}", cmake):
            installed |= set(m.group(1).split())
        self.assertEqual(used - installed, set(), "used by launch files but not installed")
        self.assertIn("scripts/mission_runner", cmake)


if __name__ == "__main__":
    parser = argparse.ArgumentParser()
    parser.add_argument("--source-dir", required=True)
    args, rest = parser.parse_known_args()
    SOURCE = os.path.abspath(args.source_dir)
    os.environ.setdefault("ROS_HOME", tempfile.mkdtemp(prefix="launch_files_"))
    unittest.main(argv=[sys.argv[0]] + rest, verbosity=2)
