#!/usr/bin/python3
"""rviz with the shipped config, rendered under Xvfb while the simulator flies, checked by its screenshot
(ctest rviz_screenshot).

Starts Xvfb on a free display (its framebuffer written to a file: -fbdir), then `roslaunch ardrone_nav sim.launch
rviz:=true` on a master of its own, flies autoInit and two short legs on vision, waits until the tracker is GOOD with
a map and the paths have poses, and reads the screen. The 3D view (the right part of rviz's window) must show the
tracker's map points (cyan), the estimate's path (green), the odometry-only path (red) and the ground truth's path
(blue): rviz/ardrone_nav.rviz gives them those colours, and nothing else in the view has them (tf is off, the
target marker is orange or white). A window that is blank, black or lacks one of them fails, naming what is missing.
The screenshot is written as PNG (--out) for people to look at.

Runs in the devel space's environment (devel/env.sh): python3 test_rviz_screenshot.py --out FILE.png
"""
import argparse
import os
import shutil
import signal
import socket
import struct
import subprocess
import sys
import tempfile
import time
import unittest

import numpy as np

OUT = None

# A flight that gives the view something to show: the map (autoInit), a climb and a leg, so that the three paths
# part. Short: the test's budget is about two minutes of wall time.
PLAN = """autoInit 500 800 4000 0.5
setInitialReachDist 0.1
setStayWithinDist 0.5
setStayTime 1
goto 0 0 1 0
goto 0.8 0 1 0
goto 0.8 0.6 1.2 0
"""


def free_port():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def free_display():
    for n in range(90, 190):
        if not os.path.exists("/tmp/.X%d-lock" % n) and not os.path.exists("/tmp/.X11-unix/X%d" % n):
            return n
    raise RuntimeError("no free X display between :90 and :189")


def read_xwd(path):
    """An XWD file (what Xvfb -fbdir writes: 32 bits a pixel, ZPixmap) as an H x W x 3 RGB array."""
    with open(path, "rb") as f:
        data = f.read()
    h = struct.unpack(">25I", data[:100])
    header_size, version, pixmap_format, depth, width, height = h[:6]
    byte_order, bits_per_pixel, bytes_per_line, ncolors = h[7], h[11], h[12], h[19]
    red_mask, green_mask, blue_mask = h[14], h[15], h[16]
    if version != 7 or pixmap_format != 2 or bits_per_pixel != 32:
        raise ValueError("unexpected XWD: version %d, format %d, %d bits a pixel" % (version, pixmap_format,
                                                                                     bits_per_pixel))
    if (red_mask, green_mask, blue_mask) != (0xFF0000, 0x00FF00, 0x0000FF):
        raise ValueError("unexpected XWD colour masks %x %x %x" % (red_mask, green_mask, blue_mask))
    offset = header_size + 12 * ncolors
    rows = np.frombuffer(data, dtype=np.uint8, count=height * bytes_per_line, offset=offset)
    pixels = rows.reshape(height, bytes_per_line)[:, : 4 * width].reshape(height, width, 4)
    # Least significant byte first (byte_order 0): B, G, R, pad.
    rgb = pixels[:, :, [2, 1, 0]] if byte_order == 0 else pixels[:, :, [1, 2, 3]]
    return rgb.astype(np.int32)


def colour_classes(view):
    """Pixel counts of the colours the config gives the map and the paths. Hue ratios, not exact values: what is
    seen through the room's see-through walls is blended with them."""
    r, g, b = view[:, :, 0], view[:, :, 1], view[:, :, 2]
    return {
        "map points (cyan)": int(((g > 170) & (b > 170) & (r < 0.6 * np.minimum(g, b))).sum()),
        "estimate path (green)": int(((g > 120) & (g > 1.6 * np.maximum(r, b))).sum()),
        # g close to b: red, not the orange of the keyframes and the target or the brown of the furniture
        "odometry-only path (red)": int(((r > 150) & (r > 1.8 * np.maximum(g, b)) & (np.abs(g - b) < 0.3 * g + 10)).sum()),
        "ground-truth path (blue)": int(((b > 150) & (b > 1.6 * np.maximum(r, g))).sum()),
    }


class RvizScreenshot(unittest.TestCase):
    def setUp(self):
        self.tmp = tempfile.mkdtemp(prefix="rviz_screenshot_")
        self.procs = []

    def tearDown(self):
        for p in reversed(self.procs):
            if p.poll() is None:
                os.killpg(p.pid, signal.SIGINT)
                try:
                    p.wait(timeout=20)
                except subprocess.TimeoutExpired:
                    os.killpg(p.pid, signal.SIGKILL)
                    p.wait()
        shutil.rmtree(self.tmp, ignore_errors=True)

    def start(self, args, env, log):
        p = subprocess.Popen(args, env=env, stdout=open(os.path.join(self.tmp, log), "w"), stderr=subprocess.STDOUT,
                             start_new_session=True)
        self.procs.append(p)
        return p

    def view(self, screen):
        """The 3D view of rviz's window in a screenshot."""
        lit = np.argwhere(screen.sum(axis=2) > 0)  # the screen outside the window is black (no window manager)
        self.assertGreater(len(lit), 0, "the screen is black: rviz drew no window")
        (top, left), (bottom, right) = lit.min(axis=0), lit.max(axis=0)
        self.assertGreater(right - left, 800, "rviz's window is only %d px wide" % (right - left))
        # right of the left dock (a third of the window), below the menu and tool bars
        return screen[top + 80: bottom, left + (right - left) // 3: right]

    def log_tail(self, log, lines=40):
        with open(os.path.join(self.tmp, log), errors="replace") as f:
            return "".join(f.readlines()[-lines:])

    def test_the_view_shows_the_map_and_the_paths(self):
        display = free_display()
        xvfb = self.start(["Xvfb", ":%d" % display, "-screen", "0", "1600x1000x24", "-fbdir", self.tmp,
                           "-nolisten", "tcp"], dict(os.environ), "xvfb.log")
        framebuffer = os.path.join(self.tmp, "Xvfb_screen0")
        deadline = time.time() + 20
        while not os.path.exists(framebuffer) and time.time() < deadline and xvfb.poll() is None:
            time.sleep(0.1)
        self.assertTrue(os.path.exists(framebuffer), "Xvfb did not start:\n" + self.log_tail("xvfb.log"))

        port = free_port()
        env = dict(os.environ)
        env.update(DISPLAY=":%d" % display, ROS_MASTER_URI="http://127.0.0.1:%d" % port, ROS_HOME=self.tmp,
                   LIBGL_ALWAYS_SOFTWARE="1", XDG_RUNTIME_DIR=self.tmp)
        ports = [free_port() for _ in range(3)]
        self.start(["roslaunch", "-p", str(port), "ardrone_nav", "sim.launch", "rviz:=true",
                    # half speed: rviz's software rendering takes a core of this kind of machine
                    "real_time_factor:=0.5", "at_port:=%d" % ports[0], "navdata_port:=%d" % ports[1],
                    "video_port:=%d" % ports[2], "trajectory_file:=%s" % os.path.join(self.tmp, "truth.tum")],
                   env, "roslaunch.log")

        os.environ.update(ROS_MASTER_URI=env["ROS_MASTER_URI"])
        import rospy
        from nav_msgs.msg import Path
        from std_srvs.srv import Trigger
        from ardrone_nav.msg import TrackerState
        from ardrone_nav.srv import LoadPlan

        deadline = time.time() + 60
        while time.time() < deadline:
            try:
                socket.create_connection(("127.0.0.1", port), timeout=1).close()
                break
            except OSError:
                time.sleep(0.5)
        import rosgraph
        master = rosgraph.Master("/rviz_screenshot_test")
        while time.time() < deadline:  # rospy reads /use_sim_time once, at init_node
            try:
                if master.hasParam("/use_sim_time"):
                    break
            except OSError:
                pass
            time.sleep(0.2)
        rospy.init_node("rviz_screenshot_test", anonymous=True, disable_signals=True)
        latest = {}
        rospy.Subscriber("/tracker/state", TrackerState, lambda m: latest.__setitem__("tracker", m))
        for topic in ("/estimator/path", "/estimator/odometry_only_path", "/sim/ground_truth_path"):
            rospy.Subscriber(topic, Path, lambda m, t=topic: latest.__setitem__(t, len(m.poses)))
        try:
            rospy.wait_for_service("/autopilot/load_plan", timeout=60)
        except rospy.ROSException:
            self.fail("the stack did not come up:\n" + self.log_tail("roslaunch.log"))
        deadline = time.time() + 60
        while "tracker" not in latest and time.time() < deadline:
            time.sleep(0.2)
        self.assertIn("tracker", latest, "no tracker/state in 60 s:\n" + self.log_tail("roslaunch.log"))
        # Before the flight the tracker has no map: the colour it is drawn in must not be found in the room alone.
        time.sleep(3.0)
        before = colour_classes(self.view(read_xwd(framebuffer)))
        print("before the flight: " + ", ".join("%s %d px" % kv for kv in before.items()))
        self.assertLess(before["map points (cyan)"], 40, "map-point colour in the view before there is a map: %s"
                        % before)
        load = rospy.ServiceProxy("/autopilot/load_plan", LoadPlan)
        deadline = time.time() + 20
        r = load(path="", text=PLAN, append=False)
        while not r.success and time.time() < deadline:  # the autopilot looks for the tracker's services once a second
            time.sleep(0.5)
            r = load(path="", text=PLAN, append=False)
        self.assertTrue(r.success, r.message)
        r = rospy.ServiceProxy("/autopilot/start", Trigger)()
        self.assertTrue(r.success, r.message)

        # The flight: until the map is made (GOOD, 3 keyframes or more) and the last leg is flown.
        deadline = time.time() + 150
        start_sim = rospy.Time.now().to_sec()
        while time.time() < deadline:
            t = latest["tracker"]
            if (t.state == TrackerState.GOOD and t.keyframes >= 3 and rospy.Time.now().to_sec() - start_sim > 30
                    and min(latest.get(k, 0) for k in ("/estimator/path", "/sim/ground_truth_path")) > 50):
                break
            time.sleep(0.5)
        t = latest["tracker"]
        self.assertEqual(t.state, TrackerState.GOOD,
                         "the tracker is not GOOD after the flight (state %d, %d keyframes)" % (t.state, t.keyframes))
        time.sleep(3.0)  # rviz draws the newest messages
        screen = read_xwd(framebuffer)
        subprocess.run(["convert", "xwd:" + framebuffer, OUT], check=False)

        view = self.view(screen)
        distinct = len(np.unique(view.reshape(-1, 3), axis=0))
        self.assertGreater(distinct, 200, "the 3D view is blank (%d distinct colours)" % distinct)
        counts = colour_classes(view)
        print("rviz screenshot %s: 3D view %dx%d px, %d colours; %s" % (
            OUT, view.shape[1], view.shape[0], distinct, ", ".join("%s %d px" % kv for kv in counts.items())))
        missing = [name for name, n in counts.items() if n < 40]
        self.assertFalse(missing, "not in the 3D view: %s (pixels: %s; screenshot %s)" % (
            ", ".join(missing), counts, OUT))


if __name__ == "__main__":
    parser = argparse.ArgumentParser()
    parser.add_argument("--out", default="rviz_screenshot.png", help="the screenshot, PNG")
    args, rest = parser.parse_known_args()
    OUT = os.path.abspath(args.out)
    os.makedirs(os.path.dirname(OUT), exist_ok=True)
    unittest.main(argv=[sys.argv[0]] + rest)
