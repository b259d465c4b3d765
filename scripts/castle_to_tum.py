#!/usr/bin/python3
"""Converts ViSP's Castle-simu sequence (Debian package visp-images-data) into a TUM RGB-D-style folder.

Usage: castle_to_tum.py --out DIR [--source DIR] [--fps 30] [--check]

Castle-simu (mbt-depth/Castle-simu/): 40 rendered 640x480 grey frames Images/Image_0001..0040.pgm of a castle model,
the camera poses CameraPose/Camera_001..040.txt as 4x4 homogeneous matrices cMo (camera <- object), depth maps
Depth/Depth_0001..0040.bin, and the intrinsics of Config/chateau.xml (px = py = 700, u0 = 320, v0 = 240, no
distortion). DIR (created; it must be new or empty) gets:

  rgb/<timestamp>.png   the frames as 8-bit grey PNG (pixels unchanged)
  rgb.txt               `timestamp filename`, frame k (0-based) at k / fps seconds
  groundtruth.txt       the camera optical frame in the object frame, oMc = cMo^-1, TUM format
  camera.yaml           ROS camera_calibration YAML: 640x480, fx = fy = 700, cx 320, cy 240, plumb_bob all zero

--check verifies that the converted poses agree with the image motion: every pixel of frame k with a depth is lifted
to 3-D with the depth map, moved to frame k+1 with the converted poses, projected, and the grey levels compared;
it prints the mean absolute difference with the converted poses, and the same with the relative motion inverted
(what a cMo / oMc mix-up gives) and with no motion, and fails unless the converted poses fit best by a wide margin.
Uses numpy only. Exit status 0 done, 1 failed (source missing or malformed, check failed), 2 bad arguments.
"""
import argparse
import os
import re
import struct
import sys
import xml.etree.ElementTree as ET

import numpy as np

DEFAULT_SOURCE = "/usr/share/visp-images-data/ViSP-images/mbt-depth/Castle-simu"
# ViSP's mbtGenericTrackingDepth example reads these depth maps as 16-bit values times 1/32768 m.
DEPTH_SCALE = 0.000030518


class Failure(Exception):
    pass


def read_pgm(path):
    """(height x width uint8 array) of a binary 8-bit PGM (P5)."""
    with open(path, "rb") as f:
        data = f.read()
    # Header: P5, width, height, maxval, separated by whitespace, with # comments.
    tokens, at = [], 0
    while len(tokens) < 4:
        m = re.compile(rb"\s*(#[^\n]*\n\s*)*(\S+)").match(data, at)
        if not m:
            raise Failure("%s: not a PGM file (header)" % path)
        tokens.append(m.group(2))
        at = m.end()
    if tokens[0] != b"P5":
        raise Failure("%s: not a binary PGM (magic %r)" % (path, tokens[0]))
    try:
        width, height, maxval = (int(t) for t in tokens[1:])
    except ValueError:
        raise Failure("%s: bad PGM header %r" % (path, tokens))
    if maxval != 255:
        raise Failure("%s: maxval %d, expected 255 (8-bit)" % (path, maxval))
    at += 1  # the single whitespace after maxval
    pixels = data[at:at + width * height]
    if len(pixels) != width * height:
        raise Failure("%s: %d pixel bytes, expected %d x %d" % (path, len(pixels), width, height))
    return np.frombuffer(pixels, dtype=np.uint8).reshape(height, width)


def write_png(path, image):
    """8-bit grey PNG with the standard library (zlib), so that no image package is needed."""
    import zlib
    height, width = image.shape
    raw = b"".join(b"\x00" + image[r].tobytes() for r in range(height))

    def chunk(kind, body):
        return struct.pack(">I", len(body)) + kind + body + struct.pack(">I", zlib.crc32(kind + body) & 0xFFFFFFFF)

    png = (b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", struct.pack(">IIBBBBB", width, height, 8, 0, 0, 0, 0)) +
           chunk(b"IDAT", zlib.compress(raw, 6)) + chunk(b"IEND", b""))
    with open(path, "wb") as f:
        f.write(png)


def read_pose(path):
    """cMo, 4 x 4, from a text file of 16 numbers."""
    try:
        with open(path) as f:
            values = [float(v) for v in f.read().split()]
    except (OSError, ValueError) as e:
        raise Failure("%s: %s" % (path, e))
    if len(values) != 16:
        raise Failure("%s: %d numbers, expected 16 (a 4x4 matrix)" % (path, len(values)))
    m = np.array(values).reshape(4, 4)
    r = m[:3, :3]
    if not np.allclose(m[3], [0, 0, 0, 1]) or np.abs(r @ r.T - np.eye(3)).max() > 1e-5 or np.linalg.det(r) < 0:
        raise Failure("%s: not a rigid transform (rotation part not orthonormal or last row not 0 0 0 1)" % path)
    return m


def read_depth(path):
    """Depth in metres (height x width float array; 0 where there is nothing)."""
    with open(path, "rb") as f:
        data = f.read()
    if len(data) < 8:
        raise Failure("%s: too short for a depth map" % path)
    height, width = struct.unpack("<II", data[:8])
    if len(data) != 8 + 2 * width * height:
        raise Failure("%s: %d bytes, expected 8 + 2 x %d x %d" % (path, len(data), width, height))
    return np.frombuffer(data[8:], dtype="<u2").reshape(height, width).astype(float) * DEPTH_SCALE


def read_intrinsics(path):
    try:
        cam = ET.parse(path).getroot().find("camera")
        return {k: float(cam.find(k).text) for k in ("px", "py", "u0", "v0")}
    except (OSError, ET.ParseError, AttributeError, ValueError) as e:
        raise Failure("%s: cannot read the camera's px, py, u0, v0 (%s)" % (path, e))


def quaternion(r):
    """(x, y, z, w), w >= 0, of a rotation matrix."""
    tr = np.trace(r)
    if tr > 0:
        s = 2.0 * np.sqrt(tr + 1.0)
        q = [(r[2, 1] - r[1, 2]) / s, (r[0, 2] - r[2, 0]) / s, (r[1, 0] - r[0, 1]) / s, 0.25 * s]
    elif r[0, 0] > r[1, 1] and r[0, 0] > r[2, 2]:
        s = 2.0 * np.sqrt(1.0 + r[0, 0] - r[1, 1] - r[2, 2])
        q = [0.25 * s, (r[0, 1] + r[1, 0]) / s, (r[0, 2] + r[2, 0]) / s, (r[2, 1] - r[1, 2]) / s]
    elif r[1, 1] > r[2, 2]:
        s = 2.0 * np.sqrt(1.0 + r[1, 1] - r[0, 0] - r[2, 2])
        q = [(r[0, 1] + r[1, 0]) / s, 0.25 * s, (r[1, 2] + r[2, 1]) / s, (r[0, 2] - r[2, 0]) / s]
    else:
        s = 2.0 * np.sqrt(1.0 + r[2, 2] - r[0, 0] - r[1, 1])
        q = [(r[0, 2] + r[2, 0]) / s, (r[1, 2] + r[2, 1]) / s, 0.25 * s, (r[1, 0] - r[0, 1]) / s]
    q = np.array(q) / np.linalg.norm(q)
    return -q if q[3] < 0 else q


def warp_residual(image_a, depth_a, image_b, k, b_from_a):
    """Mean |I_b(project(b_from_a X)) - I_a| over the pixels of a with a depth that land inside b."""
    h, w = image_a.shape
    v, u = np.nonzero(depth_a > 0)
    z = depth_a[v, u]
    x = np.stack([(u - k[0, 2]) / k[0, 0] * z, (v - k[1, 2]) / k[1, 1] * z, z])
    y = b_from_a[:3, :3] @ x + b_from_a[:3, 3:4]
    ok = y[2] > 1e-6
    ub = np.round(k[0, 0] * y[0, ok] / y[2, ok] + k[0, 2]).astype(int)
    vb = np.round(k[1, 1] * y[1, ok] / y[2, ok] + k[1, 2]).astype(int)
    inside = (ub >= 0) & (ub < w) & (vb >= 0) & (vb < h)
    a_values = image_a[v[ok][inside], u[ok][inside]].astype(float)
    b_values = image_b[vb[inside], ub[inside]].astype(float)
    return float(np.mean(np.abs(a_values - b_values))), int(inside.sum())


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0], epilog=__doc__.split("\n", 2)[2],
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--out", required=True, help="the folder to write (new or empty)")
    parser.add_argument("--source", default=DEFAULT_SOURCE, help="the Castle-simu folder (default: %(default)s)")
    parser.add_argument("--fps", type=float, default=30.0, help="frame rate of the timestamps (default 30)")
    parser.add_argument("--check", action="store_true", help="verify the poses against the image motion")
    args = parser.parse_args()
    if not args.fps > 0:
        parser.error("--fps must be positive")
    try:
        convert(args)
    except Failure as e:
        sys.stderr.write("castle_to_tum: %s\n" % e)
        return 1
    return 0


def convert(args):
    src = args.source
    if not os.path.isdir(os.path.join(src, "Images")):
        raise Failure("%s: no Images/ folder (install the Debian package visp-images-data)" % src)
    names = sorted(n for n in os.listdir(os.path.join(src, "Images")) if re.fullmatch(r"Image_\d{4}\.pgm", n))
    if not names:
        raise Failure("%s/Images: no Image_NNNN.pgm" % src)
    if os.path.exists(args.out) and (not os.path.isdir(args.out) or os.listdir(args.out)):
        raise Failure("%s exists and is not an empty directory (remove it or choose another)" % args.out)
    intr = read_intrinsics(os.path.join(src, "Config", "chateau.xml"))
    k = np.array([[intr["px"], 0, intr["u0"]], [0, intr["py"], intr["v0"]], [0, 0, 1]])
    os.makedirs(os.path.join(args.out, "rgb"), exist_ok=True)
    rgb_lines = ["# ViSP Castle-simu (visp-images-data), converted by scripts/castle_to_tum.py", "# timestamp filename"]
    gt_lines = ["# ViSP Castle-simu: camera optical frame in the object frame (oMc = cMo^-1), TUM format",
                "# timestamp tx ty tz qx qy qz qw"]
    frames = []
    for i, name in enumerate(names):
        number = int(name[6:10])
        image = read_pgm(os.path.join(src, "Images", name))
        c_m_o = read_pose(os.path.join(src, "CameraPose", "Camera_%03d.txt" % number))
        o_m_c = np.linalg.inv(c_m_o)
        t = i / args.fps
        stamp = "%.6f" % t
        write_png(os.path.join(args.out, "rgb", stamp + ".png"), image)
        rgb_lines.append("%s rgb/%s.png" % (stamp, stamp))
        q = quaternion(o_m_c[:3, :3])
        gt_lines.append("%s %.9f %.9f %.9f %.9f %.9f %.9f %.9f" % (stamp, *o_m_c[:3, 3], *q))
        frames.append((number, image, o_m_c))
    height, width = frames[0][1].shape
    with open(os.path.join(args.out, "rgb.txt"), "w") as f:
        f.write("\n".join(rgb_lines) + "\n")
    with open(os.path.join(args.out, "groundtruth.txt"), "w") as f:
        f.write("\n".join(gt_lines) + "\n")
    with open(os.path.join(args.out, "camera.yaml"), "w") as f:
        f.write("image_width: %d\nimage_height: %d\ncamera_name: castle_simu\n"
                "camera_matrix:\n  rows: 3\n  cols: 3\n  data: [%r, 0.0, %r, 0.0, %r, %r, 0.0, 0.0, 1.0]\n"
                "distortion_model: plumb_bob\n"
                "distortion_coefficients:\n  rows: 1\n  cols: 5\n  data: [0.0, 0.0, 0.0, 0.0, 0.0]\n"
                "rectification_matrix:\n  rows: 3\n  cols: 3\n  data: [1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0]\n"
                "projection_matrix:\n  rows: 3\n  cols: 4\n"
                "  data: [%r, 0.0, %r, 0.0, 0.0, %r, %r, 0.0, 0.0, 0.0, 1.0, 0.0]\n"
                % (width, height, intr["px"], intr["u0"], intr["py"], intr["v0"],
                   intr["px"], intr["u0"], intr["py"], intr["v0"]))
    print("castle_to_tum: %d frames (%dx%d) -> %s" % (len(frames), width, height, args.out))
    if args.check:
        check(src, frames, k)


def check(src, frames, k):
    """Warps each frame into the next with its depth and the converted poses; see the module doc."""
    fits, inverted, still = [], [], []
    for (na, ia, oa), (nb, ib, ob) in zip(frames, frames[1:]):
        depth = read_depth(os.path.join(src, "Depth", "Depth_%04d.bin" % na))
        b_from_a = np.linalg.inv(ob) @ oa  # camera b <- object <- camera a
        fits.append(warp_residual(ia, depth, ib, k, b_from_a)[0])
        inverted.append(warp_residual(ia, depth, ib, k, np.linalg.inv(b_from_a))[0])
        still.append(warp_residual(ia, depth, ib, k, np.eye(4))[0])
    fit, inv, none = np.mean(fits), np.mean(inverted), np.mean(still)
    print("castle_to_tum: check over %d frame pairs: mean |I_k+1(warp) - I_k| = %.2f grey levels with the converted "
          "poses, %.2f with the motion inverted, %.2f with no motion (worst pair %.2f)"
          % (len(fits), fit, inv, none, max(fits)))
    if not (fit < 0.5 * inv and fit < 0.5 * none):
        raise Failure("check failed: the converted poses do not explain the image motion better than the wrong ones")


if __name__ == "__main__":
    sys.exit(main())
