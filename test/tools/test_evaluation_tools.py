#!/usr/bin/python3
"""The tracker's evaluation tools as a user runs them: render_sequence, evaluate_ate, scripts/castle_to_tum.py, and
the trajectories of test/data/trajectories/ with scripts/make_trajectory.py.

The expected values are computed here with the standard library, independently of the C++ core: TUM parsing,
linear and slerp interpolation, the front camera's mount (0.21 m ahead, optical z = body x, x = -body y,
y = -body z), the inverse of Castle-simu's cMo, PNG headers and pixels.

Usage: test_evaluation_tools.py --tools-dir DIR --source-dir DIR [unittest options]
"""
import argparse
import math
import os
import re
import struct
import subprocess
import sys
import tempfile
import unittest
import zlib

TOOLS_DIR = None
SOURCE_DIR = None
RUN_TIMEOUT = 120  # seconds any one tool run may take
CASTLE = "/usr/share/visp-images-data/ViSP-images/mbt-depth/Castle-simu"

# ----- small pose algebra (rotation matrices as 3 lists of 3) ------------------------------------------------


def quat_to_matrix(x, y, z, w):
    n = math.sqrt(x * x + y * y + z * z + w * w)
    x, y, z, w = x / n, y / n, z / n, w / n
    return [[1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
            [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
            [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]]


def matmul(a, b):
    return [[sum(a[i][k] * b[k][j] for k in range(3)) for j in range(3)] for i in range(3)]


def matvec(a, v):
    return [sum(a[i][k] * v[k] for k in range(3)) for i in range(3)]


def transpose(a):
    return [[a[j][i] for j in range(3)] for i in range(3)]


def slerp(q0, q1, f):
    dot = sum(a * b for a, b in zip(q0, q1))
    if dot < 0:
        q1, dot = [-c for c in q1], -dot
    if dot > 1.0 - 1e-12:
        q = [a + f * (b - a) for a, b in zip(q0, q1)]
    else:
        theta = math.acos(dot)
        s0, s1 = math.sin((1 - f) * theta) / math.sin(theta), math.sin(f * theta) / math.sin(theta)
        q = [s0 * a + s1 * b for a, b in zip(q0, q1)]
    n = math.sqrt(sum(c * c for c in q))
    return [c / n for c in q]


def read_tum(path):
    poses = []
    with open(path) as f:
        for line in f:
            fields = line.split()
            if not fields or fields[0].startswith("#"):
                continue
            v = [float(x) for x in fields]
            poses.append((v[0], v[1:4], v[4:8]))
    return poses


def interpolate(poses, t):
    for (t0, p0, q0), (t1, p1, q1) in zip(poses, poses[1:]):
        if t0 <= t <= t1:
            f = (t - t0) / (t1 - t0)
            return [a + f * (b - a) for a, b in zip(p0, p1)], slerp(q0, q1, f)
    raise ValueError("time %r outside the trajectory" % t)


def rotation_angle(a, b):
    """Angle (rad) of a^T b, from |a - b|_F = 2 sqrt(2) sin(angle / 2) (acos of the trace loses small angles)."""
    frobenius = math.sqrt(sum((a[i][j] - b[i][j]) ** 2 for i in range(3) for j in range(3)))
    return 2.0 * math.asin(min(1.0, frobenius / (2.0 * math.sqrt(2.0))))


# The front camera's mount: columns are the optical axes in the body frame (x_opt = -y, y_opt = -z, z_opt = x).
MOUNT_R = [[0, 0, 1], [-1, 0, 0], [0, -1, 0]]
MOUNT_T = [0.21, 0.0, 0.0]


def png_info(path):
    """(width, height, bit depth, colour type) of a PNG file."""
    with open(path, "rb") as f:
        data = f.read(33)
    assert data[:8] == b"\x89PNG\r\n\x1a\n", path
    width, height, depth, colour = struct.unpack(">IIBB", data[16:26])
    return width, height, depth, colour


def png_grey_pixels(path):
    """Rows of an 8-bit grey, non-interlaced PNG (filters undone)."""
    with open(path, "rb") as f:
        data = f.read()
    at, idat, width, height = 8, b"", 0, 0
    while at < len(data):
        length, kind = struct.unpack(">I4s", data[at:at + 8])
        body = data[at + 8:at + 8 + length]
        if kind == b"IHDR":
            width, height = struct.unpack(">II", body[:8])
        elif kind == b"IDAT":
            idat += body
        at += 12 + length
    raw = zlib.decompress(idat)
    rows, prev = [], bytearray(width)
    for r in range(height):
        line = raw[r * (width + 1):(r + 1) * (width + 1)]
        kind, cur = line[0], bytearray(line[1:])
        for i in range(width):
            a = cur[i - 1] if i else 0
            b, c = prev[i], (prev[i - 1] if i else 0)
            if kind == 1:
                cur[i] = (cur[i] + a) & 255
            elif kind == 2:
                cur[i] = (cur[i] + b) & 255
            elif kind == 3:
                cur[i] = (cur[i] + (a + b) // 2) & 255
            elif kind == 4:
                p = a + b - c
                pa, pb, pc = abs(p - a), abs(p - b), abs(p - c)
                cur[i] = (cur[i] + (a if pa <= pb and pa <= pc else b if pb <= pc else c)) & 255
        rows.append(bytes(cur))
        prev = cur
    return rows


def read_text(path):
    with open(path) as f:
        return f.read()


def listed_images(folder):
    """(timestamp, filename) fields of a folder's rgb.txt, comments left out."""
    return [l.split() for l in read_text(os.path.join(folder, "rgb.txt")).splitlines()
            if l.strip() and not l.startswith("#")]


def run(args, timeout=RUN_TIMEOUT):
    p = subprocess.run([str(a) for a in args], stdout=subprocess.PIPE, stderr=subprocess.PIPE, timeout=timeout)
    return p.returncode, p.stdout.decode(errors="replace"), p.stderr.decode(errors="replace")


class TempDirTest(unittest.TestCase):
    def setUp(self):
        self._tmp = tempfile.TemporaryDirectory(prefix="ardrone_nav_evaluation_")
        self.tmp = self._tmp.name

    def tearDown(self):
        self._tmp.cleanup()


# ----- render_sequence ---------------------------------------------------------------------------------------

def body_trajectory_text():
    """0.5 s at 100 Hz: 0.8 m/s along a curve, yawing at 40 deg/s, rolled and pitched a few degrees."""
    lines = ["# test trajectory", "# timestamp tx ty tz qx qy qz qw"]
    for i in range(51):
        t = 10.0 + 0.01 * i
        yaw, pitch, roll = math.radians(-20 + 40 * (t - 10)), math.radians(4), math.radians(-3 + 6 * (t - 10))
        cy, sy, cp, sp, cr, sr = (math.cos(yaw / 2), math.sin(yaw / 2), math.cos(pitch / 2), math.sin(pitch / 2),
                                  math.cos(roll / 2), math.sin(roll / 2))
        q = (sr * cp * cy - cr * sp * sy, cr * sp * cy + sr * cp * sy, cr * cp * sy - sr * sp * cy,
             cr * cp * cy + sr * sp * sy)
        lines.append("%.3f %.6f %.6f %.6f %.9f %.9f %.9f %.9f" % (t, 0.8 * (t - 10), 0.3 * (t - 10) ** 2, 1.1, *q))
    return "\n".join(lines) + "\n"


class RenderSequence(TempDirTest):
    def tool(self, *args):
        return run([os.path.join(TOOLS_DIR, "render_sequence"), "--world", os.path.join(SOURCE_DIR, "worlds/room.yaml")]
                   + list(args))

    def trajectory(self):
        path = os.path.join(self.tmp, "body.tum")
        with open(path, "w") as f:
            f.write(body_trajectory_text())
        return path

    def check_folder(self, out, body, times):
        names = sorted(os.listdir(os.path.join(out, "rgb")))
        self.assertEqual(names, sorted("%.6f.png" % t for t in times))
        for name in names[:2]:
            self.assertEqual(png_info(os.path.join(out, "rgb", name)), (640, 360, 8, 0))  # 8-bit grey
        listed = listed_images(out)
        self.assertEqual(listed, [["%.6f" % t, "rgb/%.6f.png" % t] for t in times])
        truth = read_tum(os.path.join(out, "groundtruth.txt"))
        self.assertEqual(len(truth), len(times))
        poses = read_tum(body)
        for (t, p, q), expected_t in zip(truth, times):
            self.assertAlmostEqual(t, expected_t, places=8)
            body_p, body_q = interpolate(poses, t)
            r_body = quat_to_matrix(*body_q)
            centre = [a + b for a, b in zip(body_p, matvec(r_body, MOUNT_T))]
            self.assertLess(max(abs(a - b) for a, b in zip(p, centre)), 2e-8, "optical centre at %.6f" % t)
            self.assertLess(rotation_angle(quat_to_matrix(*q), matmul(r_body, MOUNT_R)), 1e-7, "rotation at %.6f" % t)
            # The optical z axis is the body's forward axis.
            z = matvec(quat_to_matrix(*q), [0, 0, 1])
            self.assertLess(max(abs(a - b) for a, b in zip(z, matvec(r_body, [1, 0, 0]))), 1e-7)
        yaml = read_text(os.path.join(out, "camera.yaml"))
        self.assertIn("image_width: 640\nimage_height: 360\ncamera_name: ardrone_front\n", yaml)
        self.assertIn("data: [570.0, 0.0, 320.0, 0.0, 570.0, 180.0, 0.0, 0.0, 1.0]", yaml)
        self.assertIn("distortion_model: plumb_bob", yaml)
        self.assertIn("data: [-0.52, 0.27, 0.0, 0.0, 0.0]", yaml)

    def test_default_effects_a_few_frames(self):
        body, out = self.trajectory(), os.path.join(self.tmp, "seq")
        code, stdout, stderr = self.tool("--trajectory", body, "--out", out, "--start", "10.1", "--duration", "0.2")
        self.assertEqual(code, 0, stderr)
        self.assertIn("rolling shutter on, motion blur on, H.264 1000 kbit/s", stdout)
        self.assertRegex(stdout, r"6/6 frames \(100 %\)")
        self.assertRegex(stdout, r"render_sequence: 6 frames in .*, [0-9.]+ ms per frame")
        self.check_folder(out, body, [10.1 + k / 30.0 for k in range(6)])

    def test_whole_trajectory_without_effects(self):
        body, out = self.trajectory(), os.path.join(self.tmp, "seq")
        code, stdout, stderr = self.tool("--trajectory", body, "--out", out, "--fps", "10", "--rolling-shutter", "off",
                                         "--motion-blur", "off", "--h264", "0", "--noise", "0", "--seed", "4")
        self.assertEqual(code, 0, stderr)
        self.assertIn("no codec", stdout)
        self.check_folder(out, body, [10.0 + k / 10.0 for k in range(6)])  # 10.0 .. 10.5: all of it

    def test_default_span_leaves_room_for_the_rows(self):
        # Rolling shutter: rows from t - 20 ms to t + 20 ms, and blur's 1 ms derivative: a frame needs [t - 21.1 ms,
        # t + 21.1 ms] of the trajectory's [10.0, 10.5]. On the 1/fps grid: 10.0333 to 10.4667 at 30 fps.
        body, out = self.trajectory(), os.path.join(self.tmp, "seq")
        code, stdout, stderr = self.tool("--trajectory", body, "--out", out, "--h264", "0")
        self.assertEqual(code, 0, stderr)
        self.check_folder(out, body, [k / 30.0 for k in range(301, 315)])

    def test_bad_arguments_exit_2(self):
        body = self.trajectory()
        out = os.path.join(self.tmp, "seq")
        cases = [
            ([], "--world, --trajectory and --out are required"),
            (["--trajectory", body], "required"),
            (["--trajectory", body, "--out", out, "--fps", "0"], "--fps must be in (0, 1000]"),
            (["--trajectory", body, "--out", out, "--fps", "x"], "'x' is not a number"),
            (["--trajectory", body, "--out", out, "--rolling-shutter", "yes"], "--rolling-shutter must be on or off"),
            (["--trajectory", body, "--out", out, "--motion-blur"], "--motion-blur needs a value"),
            (["--trajectory", body, "--out", out, "--h264", "-5"], "--h264 must be a bit rate"),
            (["--trajectory", body, "--out", out, "--duration", "0"], "--duration must be positive"),
            (["--trajectory", body, "--out", out, "--seed", "1.5"], "--seed must be an unsigned integer"),
            (["--trajectory", body, "--out", out, "--noise", "-1"], "--noise must be in [0, 50]"),
            (["--trajectory", body, "--out", out, "--bogus", "1"], "unknown argument --bogus"),
        ]
        for args, message in cases:
            code, stdout, stderr = self.tool(*args)
            self.assertEqual(code, 2, (args, stderr))
            self.assertIn(message, stderr, args)
            self.assertIn("usage:", stderr)
        self.assertFalse(os.path.exists(out))

    def test_failures_exit_1_with_the_reason(self):
        body = self.trajectory()
        bad = os.path.join(self.tmp, "bad.tum")
        with open(bad, "w") as f:
            f.write("# comment\n1.0 0 0 1 0 0 0 1\n1.5 0 0 1 0 0 0\n")
        busy = os.path.join(self.tmp, "busy")
        os.makedirs(busy)
        open(os.path.join(busy, "keep.txt"), "w").close()
        cases = [
            (["--trajectory", os.path.join(self.tmp, "missing.tum")], "missing.tum: cannot read the trajectory file"),
            (["--trajectory", bad], "bad.tum:3: expected 8 fields"),
            (["--trajectory", body, "--start", "10.0"], "start 10.000000: the first frame's rows need"),
            (["--trajectory", body, "--start", "10.3", "--duration", "1"], "but it ends at 10.500000 s"),
        ]
        for args, message in cases:
            out = os.path.join(self.tmp, "out%d" % len(os.listdir(self.tmp)))
            code, stdout, stderr = self.tool("--out", out, *args)
            self.assertEqual(code, 1, (args, stderr))
            self.assertIn(message, stderr, args)
        code, _, stderr = self.tool("--trajectory", body, "--out", busy)
        self.assertEqual(code, 1)
        self.assertIn("exists and is not an empty directory", stderr)
        code, _, stderr = run([os.path.join(TOOLS_DIR, "render_sequence"), "--world", os.path.join(self.tmp, "no.yaml"),
                               "--trajectory", body, "--out", os.path.join(self.tmp, "w")])
        self.assertEqual(code, 1)
        self.assertIn("no.yaml", stderr)


# ----- evaluate_ate -------------------------------------------------------------------------------------------

class EvaluateAte(TempDirTest):
    def tool(self, *args):
        return run([os.path.join(TOOLS_DIR, "evaluate_ate")] + list(args))

    def write(self, name, rows):
        path = os.path.join(self.tmp, name)
        with open(path, "w") as f:
            f.write("# timestamp tx ty tz qx qy qz qw\n")
            for t, p in rows:
                f.write("%.6f %.9f %.9f %.9f 0 0 0 1\n" % (t, *p))
        return path

    def test_recovers_a_similarity_with_noise(self):
        import random
        rng = random.Random(5)
        truth = [(0.02 * i, [2 * math.cos(0.02 * i), 1.5 * math.sin(0.026 * i), 1 + 0.3 * math.sin(0.04 * i)])
                 for i in range(500)]
        # estimate = S^-1 truth: p_gt = s R p_est + t with s 0.5, R 90 deg about z, t (1, 2, 3); 5 mm noise in gt units.
        s, sigma = 0.5, 0.005
        est = []
        for t, (x, y, z) in truth:
            x, y, z = x - 1, y - 2, z - 3
            est.append((t + 0.004, [(y + rng.gauss(0, sigma)) / s, (-x + rng.gauss(0, sigma)) / s,
                                    (z + rng.gauss(0, sigma)) / s]))
        gt_path, est_path = self.write("gt.txt", truth), self.write("est.txt", est)
        code, stdout, stderr = self.tool("--ground-truth", gt_path, "--estimate", est_path)
        self.assertEqual(code, 0, stderr)
        fields = stdout.split()
        values = dict(zip(fields[0:12:2], (float(v) for v in fields[1:12:2])))
        self.assertEqual(values["pairs"], 500)
        self.assertAlmostEqual(values["scale"], s, delta=0.002)
        self.assertAlmostEqual(values["rmse"], math.sqrt(3) * sigma, delta=0.0006)
        self.assertLessEqual(values["median"], values["mean"] * 1.05)
        self.assertLessEqual(values["rmse"], values["max"])
        tx, ty, tz = (float(v) for v in fields[13:16])
        self.assertLess(math.dist((tx, ty, tz), (1, 2, 3)), 0.01)
        # Without alignment the error is the whole transform; with a 1 ms limit nothing pairs.
        code, stdout, _ = self.tool("--ground-truth", gt_path, "--estimate", est_path, "--align", "none")
        self.assertEqual(code, 0)
        self.assertGreater(float(stdout.split()[5]), 1.0)
        code, _, stderr = self.tool("--ground-truth", gt_path, "--estimate", est_path, "--max-diff", "0.001")
        self.assertEqual(code, 1)
        self.assertIn("has a ground-truth pose within 0.001 s", stderr)
        code, stdout, stderr = self.tool("--ground-truth", gt_path, "--estimate", est_path, "--max-diff", "0.001",
                                         "--interpolate")
        self.assertEqual(code, 0, stderr)
        self.assertEqual(stdout.split()[1], "499")  # the last estimate is 4 ms after the last ground truth

    def test_errors(self):
        still = self.write("still.txt", [(0.1 * i, [1, 2, 3]) for i in range(20)])
        moving = self.write("moving.txt", [(0.1 * i, [i, i * i * 0.1, 0]) for i in range(20)])
        code, _, stderr = self.tool("--ground-truth", moving, "--estimate", still)
        self.assertEqual(code, 1)
        self.assertIn("cannot align the trajectories", stderr)
        code, _, stderr = self.tool("--ground-truth", os.path.join(self.tmp, "none.txt"), "--estimate", moving)
        self.assertEqual(code, 1)
        self.assertIn("none.txt: cannot read", stderr)
        for args, message in [([], "required"), (["--align", "sim2"], "--align must be sim3, se3 or none"),
                              (["--max-diff", "-1"], "--max-diff must be"), (["--x"], "unknown argument --x"),
                              (["--estimate"], "--estimate needs a value")]:
            code, _, stderr = self.tool(*(["--ground-truth", moving] + args))
            self.assertEqual(code, 2, args)
            self.assertIn(message, stderr)


# ----- castle_to_tum.py --------------------------------------------------------------------------------------

@unittest.skipUnless(os.path.isdir(CASTLE), "visp-images-data is not installed (scripts/setup)")
class CastleToTum(TempDirTest):
    def test_folder_poses_and_check(self):
        out = os.path.join(self.tmp, "castle")
        code, stdout, stderr = run(["/usr/bin/python3", os.path.join(SOURCE_DIR, "scripts/castle_to_tum.py"),
                                    "--out", out, "--check"])
        self.assertEqual(code, 0, stderr)
        m = re.search(r"= ([0-9.]+) grey levels with the converted poses, ([0-9.]+) with the motion inverted, "
                      r"([0-9.]+) with no motion", stdout)
        self.assertIsNotNone(m, stdout)
        fit, inverted, still = (float(g) for g in m.groups())
        self.assertLess(fit, 5.0)
        self.assertGreater(inverted, 3 * fit)
        self.assertGreater(still, 2 * fit)
        listed = listed_images(out)
        self.assertEqual(len(listed), 40)
        for k, (stamp, name) in enumerate(listed):
            self.assertEqual(stamp, "%.6f" % (k / 30.0))
            self.assertEqual(name, "rgb/%s.png" % stamp)
            self.assertEqual(png_info(os.path.join(out, name)), (640, 480, 8, 0))
        # Pixels unchanged: the first frame against its PGM.
        with open(os.path.join(CASTLE, "Images/Image_0001.pgm"), "rb") as f:
            pgm = f.read()
        self.assertEqual(b"".join(png_grey_pixels(os.path.join(out, listed[0][1]))), pgm[-640 * 480:])
        # groundtruth = cMo^-1 for every frame: R^T and -R^T t.
        truth = read_tum(os.path.join(out, "groundtruth.txt"))
        self.assertEqual(len(truth), 40)
        for k, (t, p, q) in enumerate(truth):
            with open(os.path.join(CASTLE, "CameraPose/Camera_%03d.txt" % (k + 1))) as f:
                v = [float(x) for x in f.read().split()]
            r = [v[0:3], v[4:7], v[8:11]]
            c_t = [v[3], v[7], v[11]]
            expected_p = [-x for x in matvec(transpose(r), c_t)]
            # The files' rotations are orthonormal to float precision (~1e-7): the converter inverts the matrix as
            # given, this test transposes the rotation; they differ by up to ~3e-8 m.
            self.assertLess(max(abs(a - b) for a, b in zip(p, expected_p)), 1e-6)
            self.assertLess(rotation_angle(quat_to_matrix(*q), transpose(r)), 1e-6)
        yaml = read_text(os.path.join(out, "camera.yaml"))
        self.assertIn("image_width: 640\nimage_height: 480\n", yaml)
        self.assertIn("data: [700.0, 0.0, 320.0, 0.0, 700.0, 240.0, 0.0, 0.0, 1.0]", yaml)
        self.assertIn("data: [0.0, 0.0, 0.0, 0.0, 0.0]", yaml)
        # A second run into the same folder is refused.
        code, _, stderr = run(["/usr/bin/python3", os.path.join(SOURCE_DIR, "scripts/castle_to_tum.py"), "--out", out])
        self.assertEqual(code, 1)
        self.assertIn("not an empty directory", stderr)


# ----- the committed trajectories ----------------------------------------------------------------------------

SYNTHETIC = ["figure8_32s", "fast", "textureless_turn", "autoinit_climb", "static", "pure_rotation"]


class Trajectories(TempDirTest):
    def path(self, name):
        return os.path.join(SOURCE_DIR, "test/data/trajectories", name + ".tum")

    def test_synthetic_ones_are_what_the_script_makes(self):
        code, _, stderr = run(["/usr/bin/python3", os.path.join(SOURCE_DIR, "scripts/make_trajectory.py"), "all",
                               "--out-dir", self.tmp])
        self.assertEqual(code, 0, stderr)
        # Equal to the printed digits; a last-digit difference is allowed, as numpy's sin and cos may differ by an
        # ulp between CPUs (SIMD paths) and land a value on the other side of a rounding boundary.
        for name in SYNTHETIC:
            made, committed = read_tum(os.path.join(self.tmp, name + ".tum")), read_tum(self.path(name))
            self.assertEqual(len(made), len(committed), name)
            for (t0, p0, q0), (t1, p1, q1) in zip(made, committed):
                self.assertEqual(t0, t1, name)
                self.assertLess(max(abs(a - b) for a, b in zip(p0 + q0, p1 + q1)), 1.5e-6, "%s at %.3f" % (name, t0))

    def stats(self, name):
        poses = read_tum(self.path(name))
        speed = yaw_rate = 0.0
        for (t0, p0, q0), (t1, p1, q1) in zip(poses, poses[1:]):
            dt = t1 - t0
            self.assertGreaterEqual(dt, 0.01 - 1e-9, name)  # at most 100 Hz (small files)
            self.assertLessEqual(dt, 0.1, name)  # and dense enough to interpolate
            speed = max(speed, math.dist(p0, p1) / dt)
            r0, r1 = quat_to_matrix(*q0), quat_to_matrix(*q1)
            yaw0, yaw1 = math.atan2(r0[1][0], r0[0][0]), math.atan2(r1[1][0], r1[0][0])
            yaw_rate = max(yaw_rate, abs((yaw1 - yaw0 + math.pi) % (2 * math.pi) - math.pi) / dt)
        return poses, speed, math.degrees(yaw_rate)

    def test_bounds_as_documented(self):
        for name, duration, speed_max, yaw_rate_max in [("figure8_32s", 32, 0.6, 30), ("fast", 15, 1.0, 60),
                                                        ("textureless_turn", 10, 0.01, 45),
                                                        ("autoinit_climb", 4, 0.5, 0.01), ("static", 3, 0, 0),
                                                        ("pure_rotation", 3, 0.1, 20)]:
            poses, speed, yaw_rate = self.stats(name)
            self.assertGreaterEqual(poses[-1][0] - poses[0][0], duration - 1e-9, name)
            self.assertLessEqual(speed, speed_max + 1e-3, name)
            self.assertLessEqual(yaw_rate, yaw_rate_max + 0.05, name)
            self.assertLess(os.path.getsize(self.path(name)), 400 * 1024, name)
        _, speed, yaw_rate = self.stats("fast")
        self.assertGreater(speed, 0.99)
        self.assertGreater(yaw_rate, 59)

    def test_square_mission_is_the_cut_flight(self):
        poses, speed, yaw_rate = self.stats("square_mission")  # also: 100 Hz at most, no gap over 0.1 s
        self.assertLess(os.path.getsize(self.path("square_mission")), 400 * 1024)
        # A second on the ground before take-off, then the flight, and at rest on the ground at the end.
        self.assertTrue(all(math.dist(p, poses[0][1]) <= 0.002 for t, p, _ in poses if t < poses[0][0] + 0.99))
        self.assertLess(poses[0][1][2], 0.01)
        self.assertLess(poses[-1][1][2], 0.02)
        self.assertGreater(max(p[2] for _, p, _ in poses), 0.9)
        self.assertGreater(max(math.hypot(p[0], p[1]) for _, p, _ in poses), 1.0)
        self.assertGreater(poses[-1][0] - poses[0][0], 25.0)
        self.assertLess(speed, 2.0)

    def test_pure_rotation_keeps_the_optical_centre(self):
        poses = read_tum(self.path("pure_rotation"))
        centres = [[a + b for a, b in zip(p, matvec(quat_to_matrix(*q), MOUNT_T))] for _, p, q in poses]
        spread = max(math.dist(c, centres[0]) for c in centres)
        self.assertLess(spread, 2e-6)
        turned = rotation_angle(quat_to_matrix(*poses[0][2]), quat_to_matrix(*poses[-1][2]))
        self.assertGreater(math.degrees(turned), 45)

    def test_static_does_not_move(self):
        poses = read_tum(self.path("static"))
        self.assertTrue(all(p == poses[0][1] and q == poses[0][2] for _, p, q in poses))

    def test_tilt_follows_the_horizontal_acceleration(self):
        # a_horizontal = g tan(tilt) with a from second differences of the positions (a 10 ms grid).
        poses = read_tum(self.path("fast"))
        worst = 0.0
        for (t0, p0, _), (t1, p1, q1), (t2, p2, _) in zip(poses, poses[1:], poses[2:]):
            a = [(x2 - 2 * x1 + x0) / (t1 - t0) ** 2 for x0, x1, x2 in zip(p0, p1, p2)]
            up = matvec(quat_to_matrix(*q1), [0, 0, 1])
            tan_tilt = math.hypot(up[0], up[1]) / up[2]
            worst = max(worst, abs(math.hypot(a[0], a[1]) - 9.81 * tan_tilt))
        # m/s^2, against a 1.6 m/s^2 peak: what the file's 6 decimals (up to 0.02) and the 10 ms grid leave.
        self.assertLess(worst, 0.05)


def main():
    global TOOLS_DIR, SOURCE_DIR
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--tools-dir", required=True, help="directory holding render_sequence and evaluate_ate")
    parser.add_argument("--source-dir", required=True, help="the repository (worlds/, scripts/, test/data/)")
    args, rest = parser.parse_known_args()
    TOOLS_DIR = os.path.abspath(args.tools_dir)
    SOURCE_DIR = os.path.abspath(args.source_dir)
    unittest.main(argv=[sys.argv[0]] + rest, verbosity=2)


if __name__ == "__main__":
    main()
