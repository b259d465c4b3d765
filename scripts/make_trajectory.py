#!/usr/bin/python3
"""Writes the synthetic body trajectories of test/data/trajectories/ (TUM format, map <- body, REP 103).

Usage: make_trajectory.py SHAPE [--out FILE] [--rate HZ] [--check]
       make_trajectory.py all --out-dir DIR
       make_trajectory.py from-flight GROUND_TRUTH.tum --out FILE [--rate HZ] [--name NAME]

Shapes (docs/evaluation.md and test/data/trajectories/README.md say what each is for):
  figure8_32s       32 s in the default room: hover at 0.8 m, climb to 1.2 m, two figure-eights (1.8 m x 0.7 m,
                    +-0.15 m in height) with yaw swinging +-25 deg about +x; speed <= 0.6 m/s, yaw rate <= 30 deg/s
  fast              1 m/s legs (a 3 m lateral leg, a 2.5 m forward leg sideways, a 2.5 m lateral leg, a diagonal)
                    joined by 60 deg/s yaw turns of 60 and 90 deg; 21.6 s
  textureless_turn  hover facing +x at (-1.5, -2.0, 1.3), turn at up to 45 deg/s to face the plain white right wall
                    (the camera 0.79 m from it: no FAST corner), hold 2 s, turn back, hold 3 s
  autoinit_climb    tum_ardrone's `autoInit 500 800` after take-off: hover 2 s at 0.8 m, climb 0.25 m at up to
                    0.5 m/s, hover 2 s
  static            3 s without motion at (0, 0, 1) facing +x
  pure_rotation     3 s of yaw at up to 20 deg/s about the front camera's optical centre, which stays at
                    (0.21, 0, 1): the body moves on a circle of 0.21 m around it

from-flight takes the simulator's ground truth of a flight (scripts/run writes ground_truth.tum, 200 Hz) and keeps
the part where the drone moves, from 1 s before it starts to move until it comes to rest after landing, resampled
to --rate (position linear, rotation slerp).

How a trajectory is made: position and yaw are designed as smooth functions of time (legs and turns follow a
velocity profile that ramps up and down with a quintic smoothstep, so acceleration and jerk are continuous; the
figure-eight's phase speed ramps the same way). The drone cannot follow a designed acceleration at once: its attitude
loop answers in ~0.1-0.2 s. So the designed acceleration is taken as the command and the flown acceleration is that
command through a first-order 0.15 s lag (the same as passing the designed positions through that lag, which makes
the flown path trail the designed one by ~0.15 s). The tilt is then exactly what that path needs: the thrust, along
body z, points along a + g e_z, i.e. |a_horizontal| = g tan(tilt) at every sample, and it changes no faster than the
attitude response. pure_rotation is the exception: its positions follow from the fixed optical centre and the
attitude (solved by fixed-point passes), its tilt from their acceleration. Sampled at 100 Hz (1 ms internally for the
derivatives). Deterministic: no random numbers. --check prints each trajectory's figures.
"""
import argparse
import math
import os
import sys

import numpy as np

G = 9.81                    # m/s^2
ATTITUDE_TAU = 0.15         # s, the attitude loop's response (0.1-0.2 s)
CAMERA_AHEAD = 0.21         # m, front camera optical centre ahead of the body origin
                            # (CameraRendererConfig::ardroneFront().body_from_camera)
INTERNAL_DT = 0.001         # s
DEG = math.pi / 180.0


# ----- profiles ------------------------------------------------------------------------------------------------

def smoothstep(x):
    """Quintic 0 -> 1 on [0, 1] with zero first and second derivatives at both ends."""
    x = np.clip(x, 0.0, 1.0)
    return x * x * x * (10.0 + x * (-15.0 + 6.0 * x))


def trapezoid_progress(t, duration, ramp):
    """Progress 0 -> 1 over `duration` with a velocity that ramps up over `ramp` (quintic), cruises, ramps down.

    The velocity of the ramp is smoothstep(t / ramp) times the cruise velocity, so the distance covered during a
    ramp is half of cruise * ramp, and the whole move covers cruise * (duration - ramp).
    """
    ramp = min(ramp, duration / 2.0)
    t = np.clip(t, 0.0, duration)
    # Integral of smoothstep(x) from 0 to x: x^4 (2.5 - 3 x + x^2) ... = x^6 - 3 x^5 + 2.5 x^4.
    def ramp_integral(x):
        x = np.clip(x, 0.0, 1.0)
        return x ** 4 * (2.5 + x * (-3.0 + x))
    up = ramp * ramp_integral(t / ramp)
    cruise = np.clip(t - ramp, 0.0, duration - 2 * ramp)
    down_t = np.clip(t - (duration - ramp), 0.0, ramp)
    down = ramp * (0.5 - ramp_integral(1.0 - down_t / ramp)) * (down_t > 0)
    return (up + cruise + down) / (duration - ramp)


class Segments:
    """Waypoints (x, y, z, yaw_deg) joined by moves whose duration keeps speed and yaw rate within limits."""

    def __init__(self, start):
        self.points = [np.array(start, dtype=float)]
        self.moves = []  # (t_start, duration, ramp, a, b)
        self.t = 0.0

    def hover(self, seconds):
        p = self.points[-1]
        self.moves.append((self.t, seconds, seconds / 2, p, p))
        self.t += seconds

    def move(self, to, v_max=None, yaw_rate_max=None, ramp=0.5):
        a, b = self.points[-1], np.array(to, dtype=float)
        dist = np.linalg.norm(b[:3] - a[:3])
        turn = abs(b[3] - a[3])
        need = max(dist / v_max if v_max else 0.0, turn / yaw_rate_max if yaw_rate_max else 0.0, ramp)
        duration = need + ramp  # peak rate = amount / (duration - ramp)
        self.moves.append((self.t, duration, ramp, a, b))
        self.points.append(b)
        self.t += duration

    def sample(self, t):
        out = np.zeros((len(t), 4))
        for (t0, d, ramp, a, b) in self.moves:
            sel = (t >= t0) & (t <= t0 + d + 1e-12)
            u = trapezoid_progress(t[sel] - t0, d, ramp)
            out[sel] = a + np.outer(u, b - a)
        out[t > self.t] = self.points[-1]
        return out[:, :3], out[:, 3] * DEG


# ----- shapes: each returns (time array at INTERNAL_DT, positions N x 3, yaw N) ---------------------------------

def figure8_32s():
    duration = 32.0
    t = np.arange(0.0, duration + INTERNAL_DT / 2, INTERNAL_DT)
    climb = Segments([0.5, 0.5, 0.8, 0.0])
    climb.hover(1.0)
    climb.move([0.5, 0.5, 1.2, 0.0], v_max=0.4, ramp=0.8)
    p, yaw = climb.sample(t)
    # Figure-eights from t8 to duration - 1: phase speed ramps in and out over 2 s.
    t8, t_end, ramp = climb.t + 0.5, duration - 1.0, 2.0
    loops = 2
    # Phase phi(t) = omega * (duration-weighted progress): progress from trapezoid_progress covers [0, 1].
    u = trapezoid_progress(t - t8, t_end - t8, ramp)
    phi = 2.0 * math.pi * loops * u
    active = (t >= t8)
    centre = np.array([0.5, 0.5, 1.2])
    fig = np.stack([centre[0] + 0.35 * np.sin(2.0 * phi), centre[1] + 0.9 * np.sin(phi),
                    centre[2] + 0.15 * np.sin(phi)], axis=1)
    p[active] = fig[active]
    yaw = np.where(active, 25.0 * DEG * np.sin(phi), yaw)
    return t, p, yaw


def fast():
    s = Segments([-1.0, -1.5, 1.2, 0.0])
    v, w = 1.0, 60.0
    s.hover(1.0)
    s.move([-1.0, 1.5, 1.2, 0.0], v_max=v, ramp=1.0)            # lateral leg, 3 m to the left
    s.move([-1.0, 1.5, 1.2, 60.0], yaw_rate_max=w, ramp=0.5)      # turn left, towards the bricks and the bookcase
    s.move([1.5, 1.5, 1.2, 60.0], v_max=v, ramp=1.0)              # forward leg, 2.5 m, flown 60 deg sideways
    s.move([1.5, 1.5, 1.2, -30.0], yaw_rate_max=w, ramp=0.5)      # 90 deg turn right
    s.move([1.5, -1.0, 1.2, -30.0], v_max=v, ramp=1.0)            # lateral leg, 2.5 m to the right
    s.move([1.5, -1.0, 1.2, 30.0], yaw_rate_max=w, ramp=0.5)      # 60 deg turn left
    s.move([-1.0, -1.5, 1.2, 0.0], v_max=v, yaw_rate_max=w, ramp=1.0)  # diagonal back, turning to +x
    s.hover(1.0)
    t = np.arange(0.0, s.t + INTERNAL_DT / 2, INTERNAL_DT)
    p, yaw = s.sample(t)
    return t, p, yaw


def textureless_turn():
    s = Segments([-1.5, -2.0, 1.3, 0.0])
    s.hover(2.0)
    s.move([-1.5, -2.0, 1.3, -90.0], yaw_rate_max=45.0, ramp=0.4)  # to the plain white right wall, 0.79 m away
    s.hover(2.0)
    s.move([-1.5, -2.0, 1.3, 0.0], yaw_rate_max=45.0, ramp=0.4)
    s.hover(3.0)
    t = np.arange(0.0, s.t + INTERNAL_DT / 2, INTERNAL_DT)
    p, yaw = s.sample(t)
    return t, p, yaw


def autoinit_climb():
    s = Segments([0.0, 0.0, 0.8, 0.0])
    s.hover(2.0)
    s.move([0.0, 0.0, 1.05, 0.0], v_max=0.5, ramp=0.3)
    s.hover(2.0)
    t = np.arange(0.0, s.t + INTERNAL_DT / 2, INTERNAL_DT)
    p, yaw = s.sample(t)
    return t, p, yaw


def static():
    t = np.arange(0.0, 3.0 + INTERNAL_DT / 2, INTERNAL_DT)
    return t, np.tile([0.0, 0.0, 1.0], (len(t), 1)), np.zeros(len(t))


def pure_rotation():
    t = np.arange(0.0, 3.0 + INTERNAL_DT / 2, INTERNAL_DT)
    ramp = 0.4  # the yaw rate's ramp: the tangential acceleration it asks of the body needs ~2 deg of tilt
    turn = 20.0 * (3.0 - ramp)  # deg: the profile's peak rate is turn / (duration - ramp) = 20 deg/s
    yaw = (-turn / 2 + turn * trapezoid_progress(t, 3.0, ramp)) * DEG
    # Positions follow from the orientation (optical centre fixed), which needs the tilt, which needs the
    # positions: two fixed-point passes settle it (the tilt is ~0.1 deg).
    centre = np.array([CAMERA_AHEAD, 0.0, 1.0])
    p = centre - CAMERA_AHEAD * np.stack([np.cos(yaw), np.sin(yaw), np.zeros(len(t))], axis=1)
    return t, p, yaw, centre


SHAPES = {
    "figure8_32s": figure8_32s,
    "fast": fast,
    "textureless_turn": textureless_turn,
    "autoinit_climb": autoinit_climb,
    "static": static,
    "pure_rotation": pure_rotation,
}


# ----- attitude ------------------------------------------------------------------------------------------------

def lowpass(x, dt, tau):
    """Causal first-order low-pass (the attitude loop's lag), started at rest on the signal's first value."""
    alpha = dt / (tau + dt)
    y = np.array(x, dtype=float)
    for i in range(1, len(y)):
        y[i] = y[i - 1] + alpha * (x[i] - y[i - 1])
    return y


def rotation_matrices(yaw, pitch, roll):
    """R = Rz(yaw) Ry(pitch) Rx(roll), N x 3 x 3."""
    cy, sy, cp, sp, cr, sr = np.cos(yaw), np.sin(yaw), np.cos(pitch), np.sin(pitch), np.cos(roll), np.sin(roll)
    r = np.empty((len(yaw), 3, 3))
    r[:, 0, 0] = cy * cp
    r[:, 0, 1] = cy * sp * sr - sy * cr
    r[:, 0, 2] = cy * sp * cr + sy * sr
    r[:, 1, 0] = sy * cp
    r[:, 1, 1] = sy * sp * sr + cy * cr
    r[:, 1, 2] = sy * sp * cr - cy * sr
    r[:, 2, 0] = -sp
    r[:, 2, 1] = cp * sr
    r[:, 2, 2] = cp * cr
    return r


def tilt_for(p, yaw, dt):
    """Roll and pitch that put the thrust along a + g e_z, with a the acceleration of the positions p."""
    a = np.gradient(np.gradient(p, dt, axis=0), dt, axis=0)
    thrust = a + np.array([0.0, 0.0, G])
    # Into the yaw-only frame: d = Rz(yaw)^T thrust / |thrust| = (cos(roll) sin(pitch), -sin(roll), cos(roll) cos(pitch)).
    c, s = np.cos(yaw), np.sin(yaw)
    dx = c * thrust[:, 0] + s * thrust[:, 1]
    dy = -s * thrust[:, 0] + c * thrust[:, 1]
    dz = thrust[:, 2]
    n = np.sqrt(dx * dx + dy * dy + dz * dz)
    return -np.arcsin(dy / n), np.arctan2(dx, dz)


def quaternions(r):
    """Unit quaternions (x, y, z, w), w >= 0, of rotation matrices N x 3 x 3 (Shepperd's method)."""
    q = np.empty((len(r), 4))
    for i, m in enumerate(r):
        tr = m[0, 0] + m[1, 1] + m[2, 2]
        if tr > 0:
            s = 2.0 * math.sqrt(tr + 1.0)
            q[i] = [(m[2, 1] - m[1, 2]) / s, (m[0, 2] - m[2, 0]) / s, (m[1, 0] - m[0, 1]) / s, 0.25 * s]
        elif m[0, 0] > m[1, 1] and m[0, 0] > m[2, 2]:
            s = 2.0 * math.sqrt(1.0 + m[0, 0] - m[1, 1] - m[2, 2])
            q[i] = [0.25 * s, (m[0, 1] + m[1, 0]) / s, (m[0, 2] + m[2, 0]) / s, (m[2, 1] - m[1, 2]) / s]
        elif m[1, 1] > m[2, 2]:
            s = 2.0 * math.sqrt(1.0 + m[1, 1] - m[0, 0] - m[2, 2])
            q[i] = [(m[0, 1] + m[1, 0]) / s, 0.25 * s, (m[1, 2] + m[2, 1]) / s, (m[0, 2] - m[2, 0]) / s]
        else:
            s = 2.0 * math.sqrt(1.0 + m[2, 2] - m[0, 0] - m[1, 1])
            q[i] = [(m[0, 2] + m[2, 0]) / s, (m[1, 2] + m[2, 1]) / s, 0.25 * s, (m[1, 0] - m[0, 1]) / s]
    q /= np.linalg.norm(q, axis=1)[:, None]
    q[q[:, 3] < 0] *= -1.0
    return q


def make(shape):
    """(t, positions, rotation matrices, statistics) of a shape at INTERNAL_DT."""
    result = SHAPES[shape]()
    t, p, yaw = result[:3]
    dt = INTERNAL_DT
    if shape == "pure_rotation":
        centre = result[3]
        for _ in range(4):  # optical centre fixed under the full attitude, which depends on the positions
            roll, pitch = tilt_for(p, yaw, dt)
            p = centre - CAMERA_AHEAD * rotation_matrices(yaw, pitch, roll)[:, :, 0]
    else:
        p = np.stack([lowpass(p[:, k], dt, ATTITUDE_TAU) for k in range(3)], axis=1)
    roll, pitch = tilt_for(p, yaw, dt)
    r = rotation_matrices(yaw, pitch, roll)
    v = np.gradient(p, dt, axis=0)
    a = np.gradient(v, dt, axis=0)
    yaw_rate = np.gradient(np.unwrap(yaw), dt)
    tilt = np.degrees(np.arccos(np.clip(r[:, 2, 2], -1, 1)))
    camera = p + CAMERA_AHEAD * r[:, :, 0]
    stats = {
        "duration_s": t[-1] - t[0],
        "speed_max_m_s": float(np.max(np.linalg.norm(v, axis=1))),
        "horizontal_acceleration_max_m_s2": float(np.max(np.linalg.norm(a[:, :2], axis=1))),
        "yaw_rate_max_deg_s": float(np.degrees(np.max(np.abs(yaw_rate)))),
        "tilt_max_deg": float(np.max(tilt)),
        "tilt_rate_max_deg_s": float(np.degrees(np.max(np.abs(np.gradient(np.radians(tilt), dt))))),
        "tan_tilt_residual_max": float(np.max(np.abs(np.tan(np.radians(tilt)) * (G + a[:, 2]) -
                                                     np.linalg.norm(a[:, :2], axis=1)))),
        "camera_centre_travel_m": float(np.max(np.linalg.norm(camera - camera[0], axis=1))),
        "height_min_m": float(np.min(p[:, 2])),
        "height_max_m": float(np.max(p[:, 2])),
    }
    return t, p, r, stats


def tum_text(shape, t, p, r, rate):
    step = int(round(1.0 / (rate * INTERNAL_DT)))
    idx = np.arange(0, len(t), step)
    q = quaternions(r[idx])
    lines = ["# %s: synthetic AR.Drone 2.0 body trajectory, map <- body (REP 103), TUM format" % shape,
             "# made by scripts/make_trajectory.py %s (--rate %g)" % (shape, rate),
             "# timestamp tx ty tz qx qy qz qw"]
    for k, i in enumerate(idx):
        lines.append("%.3f %.6f %.6f %.6f %.8f %.8f %.8f %.8f" % (t[i], p[i, 0], p[i, 1], p[i, 2], *q[k]))
    return "\n".join(lines) + "\n"


def slerp_rows(q0, q1, f):
    """Row-wise slerp of unit quaternions (x, y, z, w), the shorter way."""
    dot = np.sum(q0 * q1, axis=1)
    q1 = np.where(dot[:, None] < 0, -q1, q1)
    dot = np.abs(dot)
    theta = np.arccos(np.clip(dot, -1.0, 1.0))
    small = theta < 1e-9
    sin = np.where(small, 1.0, np.sin(theta))
    w0 = np.where(small, 1.0 - f, np.sin((1.0 - f) * theta) / sin)
    w1 = np.where(small, f, np.sin(f * theta) / sin)
    q = w0[:, None] * q0 + w1[:, None] * q1
    return q / np.linalg.norm(q, axis=1)[:, None]


def from_flight(path, rate, name):
    """The moving part of a flight's ground truth, resampled: TUM text."""
    rows = []
    with open(path) as f:
        for number, line in enumerate(f, 1):
            fields = line.split()
            if not fields or fields[0].startswith("#"):
                continue
            if len(fields) != 8:
                raise SystemExit("make_trajectory: %s:%d: expected 8 fields" % (path, number))
            rows.append([float(x) for x in fields])
    data = np.array(rows)
    t, p, q = data[:, 0], data[:, 1:4], data[:, 4:8]
    q = q / np.linalg.norm(q, axis=1)[:, None]
    moved = np.linalg.norm(p - p[0], axis=1) > 0.002
    if not moved.any():
        raise SystemExit("make_trajectory: %s: the drone never moves" % path)
    first = t[np.argmax(moved)]
    # At rest after landing: the last sample whose position differs from the final one by more than 1 mm.
    still = np.linalg.norm(p - p[-1], axis=1) <= 0.001
    last = t[len(t) - np.argmin(still[::-1])] if not still.all() else t[-1]
    start, end = max(t[0], first - 1.0), last
    grid = np.arange(math.ceil(start * rate - 1e-9), math.floor(end * rate + 1e-9) + 1) / rate
    i = np.clip(np.searchsorted(t, grid, side="right") - 1, 0, len(t) - 2)
    f = np.clip((grid - t[i]) / (t[i + 1] - t[i]), 0.0, 1.0)
    pos = p[i] + f[:, None] * (p[i + 1] - p[i])
    quat = slerp_rows(q[i], q[i + 1], f)
    quat[quat[:, 3] < 0] *= -1.0
    lines = ["# %s: AR.Drone 2.0 body trajectory of a simulated flight (scripts/run), map <- body (REP 103), TUM" % name,
             "# made by scripts/make_trajectory.py from-flight %s (--rate %g): %.2f s to %.2f s of the flight"
             % (os.path.basename(path), rate, grid[0], grid[-1]),
             "# timestamp tx ty tz qx qy qz qw"]
    for k in range(len(grid)):
        lines.append("%.3f %.6f %.6f %.6f %.8f %.8f %.8f %.8f" % (grid[k], *pos[k], *quat[k]))
    return "\n".join(lines) + "\n"


def main():
    if len(sys.argv) > 1 and sys.argv[1] == "from-flight":
        parser = argparse.ArgumentParser(prog="make_trajectory.py from-flight",
                                         description="the moving part of a flight's ground truth, resampled")
        parser.add_argument("ground_truth", help="the simulator's ground truth (scripts/run: ground_truth.tum)")
        parser.add_argument("--out", required=True)
        parser.add_argument("--rate", type=float, default=100.0)
        parser.add_argument("--name", default="square_mission")
        args = parser.parse_args(sys.argv[2:])
        if not 0 < args.rate <= 1000:
            parser.error("--rate must be in (0, 1000]")
        text = from_flight(args.ground_truth, args.rate, args.name)
        with open(args.out, "w") as f:
            f.write(text)
        return 0
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0], epilog=__doc__.split("\n", 2)[2],
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("shape", choices=sorted(SHAPES) + ["all"])
    parser.add_argument("--out", help="output file (default: standard output)")
    parser.add_argument("--out-dir", help="with 'all': write <shape>.tum for every shape into this directory")
    parser.add_argument("--rate", type=float, default=100.0, help="samples per second, at most 1000 (default 100)")
    parser.add_argument("--check", action="store_true", help="print the trajectory's figures to standard error")
    args = parser.parse_args()
    if not (0 < args.rate <= 1000) or abs(1.0 / (args.rate * INTERNAL_DT) - round(1.0 / (args.rate * INTERNAL_DT))) > 1e-9:
        parser.error("--rate must divide 1000 Hz (1000, 500, 200, 100, 50, ...)")
    shapes = sorted(SHAPES) if args.shape == "all" else [args.shape]
    if args.shape == "all" and not args.out_dir:
        parser.error("'all' needs --out-dir")
    for shape in shapes:
        t, p, r, stats = make(shape)
        text = tum_text(shape, t, p, r, args.rate)
        if args.out_dir:
            os.makedirs(args.out_dir, exist_ok=True)
            with open(os.path.join(args.out_dir, shape + ".tum"), "w") as f:
                f.write(text)
        elif args.out:
            with open(args.out, "w") as f:
                f.write(text)
        else:
            sys.stdout.write(text)
        if args.check or args.out_dir:
            sys.stderr.write("%s: %s\n" % (shape, ", ".join("%s %.3f" % kv for kv in stats.items())))
    return 0


if __name__ == "__main__":
    sys.exit(main())
