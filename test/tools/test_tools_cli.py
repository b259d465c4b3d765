#!/usr/bin/python3
"""The user tools navdata_dump and pave_dump against inputs built here, byte by byte, independently of the C++ core.

Navdata packets, PaVE frames, IPv4/UDP/TCP headers and pcap files are written with struct from the protocol notes
(docs/wire-protocol.md), so that a mistake shared by the core's encoders and decoders cannot hide. The
live modes run against small fake drones on 127.0.0.1 (ephemeral ports, short timeouts). H.264 decoding is checked
on a real stream when the codec_selfcheck tool is there to serve one.

Usage: test_tools_cli.py --tools-dir DIR [unittest options]
"""
import argparse
import json
import math
import os
import socket
import struct
import subprocess
import sys
import tempfile
import threading
import time
import unittest

TOOLS_DIR = None
RUN_TIMEOUT = 60  # seconds any one tool run may take before the test fails

# ----- navdata -----------------------------------------------------------------------------------------------

NAVDATA_MAGIC = 0x55667788
BOOTSTRAP = bytes.fromhex("88776655 100c804f 01000000 00000000 ffff0800 a6020000")
# SDK sizes of options 0..27 as a real full-mode packet has them (2120 bytes in all with header and checksum).
OPTION_SIZES = [148, 8, 52, 46, 16, 12, 88, 16, 24, 76, 56, 16, 44, 92, 108, 364, 328, 8, 40, 65, 12, 18, 75, 56,
                72, 32, 8, 216]
STATE_DEMO = 1 << 10
STATE_BOOTSTRAP = 1 << 11
STATE_ACK = 1 << 6


def option(tag, payload):
    return struct.pack("<HH", tag, 4 + len(payload)) + payload


def navdata_packet(state, seq, options, vision=0, corrupt_checksum=False):
    body = struct.pack("<IIII", NAVDATA_MAGIC, state, seq, vision) + b"".join(options)
    cks = sum(body) & 0xFFFFFFFF
    if corrupt_checksum:
        cks ^= 1
    return body + option(0xFFFF, struct.pack("<I", cks))


def demo_option(ctrl_state=2 << 16, battery=87, theta=1500.0, phi=-2500.0, psi=90000.0, altitude=1234,
                vx=100.5, vy=-200.25, vz=3.0, num_frames=42):
    payload = struct.pack("<IIfffifffI", ctrl_state, battery, theta, phi, psi, altitude, vx, vy, vz, num_frames)
    return option(0, payload + bytes(148 - 4 - len(payload)))


def time_option(seconds, micros):
    return option(1, struct.pack("<I", (seconds << 21) | micros))


def full_packet(seq):
    """A 2120-byte full-mode packet: every option 0..27 with its SDK size (zeros except demo and time)."""
    opts = [demo_option(), time_option(12, 345678)]
    for tag in range(2, 28):
        opts.append(option(tag, bytes(OPTION_SIZES[tag] - 4)))
    packet = navdata_packet(0x0F800010, seq, opts)
    assert len(packet) == 2120, len(packet)
    return packet


# ----- PaVE --------------------------------------------------------------------------------------------------

def pave_frame(frame_number, payload, frame_type=3, header_size=64, timestamp_ms=None, position=0):
    timestamp_ms = frame_number * 33 if timestamp_ms is None else timestamp_ms
    header = struct.pack("<4sBBHIHHHHIIBBBBIIHBBBBBBI", b"PaVE", 2, 4, header_size, len(payload), 640, 368, 640, 360,
                         frame_number, timestamp_ms, 1, 0, frame_type, 0, position & 0xFFFFFFFF, position >> 32,
                         0, 1, 0, 0, 0, 0, 0, len(payload))
    assert len(header) == 52
    return header + bytes(header_size - len(header)) + payload


def fake_access_unit(n):
    """An Annex-B-looking payload (access unit delimiter + filler) that needs no decoder."""
    return b"\x00\x00\x00\x01\x09\x10" + bytes([0xAA]) * n


def split_pave(stream):
    """(offset, header fields) of each complete frame in a PaVE byte stream; the end of the last whole frame."""
    frames, at = [], 0
    while at + 64 <= len(stream):
        assert stream[at:at + 4] == b"PaVE", at
        header_size, payload_size = struct.unpack_from("<HI", stream, at + 6)
        if at + header_size + payload_size > len(stream):
            break
        frames.append((at, struct.unpack_from("<I", stream, at + 20)[0]))
        at += header_size + payload_size
    return frames, at


# ----- IPv4 / UDP / TCP / pcap -------------------------------------------------------------------------------

DRONE = "192.168.1.1"
CLIENT = "192.168.1.2"


def ip_checksum(header):
    s = sum(struct.unpack("!%dH" % (len(header) // 2), header))
    while s >> 16:
        s = (s & 0xFFFF) + (s >> 16)
    return ~s & 0xFFFF


def ipv4(src, dst, proto, payload, ident=0, offset=0, more=False):
    flags = (0x2000 if more else 0) | (offset // 8)
    header = struct.pack("!BBHHHBBH4s4s", 0x45, 0, 20 + len(payload), ident, flags, 64, proto, 0,
                         socket.inet_aton(src), socket.inet_aton(dst))
    header = header[:10] + struct.pack("!H", ip_checksum(header)) + header[12:]
    return header + payload


def udp(sport, dport, payload):
    return struct.pack("!HHHH", sport, dport, 8 + len(payload), 0) + payload  # checksum 0: none


def tcp(sport, dport, seq, flags, payload, ack=1):
    return struct.pack("!HHIIBBHHH", sport, dport, seq & 0xFFFFFFFF, ack & 0xFFFFFFFF, 5 << 4, flags, 65535, 0, 0) + payload


TCP_FIN, TCP_SYN, TCP_PSH, TCP_ACK = 0x01, 0x02, 0x08, 0x10


def fragments(src, dst, proto, payload, ident, mtu=1500):
    """IPv4 fragments of one datagram, as a host with this MTU sends them."""
    piece = (mtu - 20) // 8 * 8
    out = []
    for at in range(0, len(payload), piece):
        chunk = payload[at:at + piece]
        out.append(ipv4(src, dst, proto, chunk, ident, at, at + len(chunk) < len(payload)))
    return out


def ethernet(ip_packet):
    return bytes.fromhex("020000000002" "020000000001") + struct.pack("!H", 0x0800) + ip_packet


def linux_sll(ip_packet):
    return struct.pack("!HHH8sH", 0, 1, 6, bytes.fromhex("0200000000010000"), 0x0800) + ip_packet


def pcap(linktype, frames, t0=1700000000.0):
    out = [struct.pack("<IHHiIII", 0xA1B2C3D4, 2, 4, 0, 0, 262144, linktype)]
    for i, frame in enumerate(frames):
        t = t0 + 0.001 * i
        out.append(struct.pack("<IIII", int(t), int(round((t - int(t)) * 1e6)), len(frame), len(frame)) + frame)
    return b"".join(out)


# ----- running the tools -------------------------------------------------------------------------------------

def tool_path(name):
    return os.path.join(TOOLS_DIR, name)


def run_tool(name, *args, timeout=RUN_TIMEOUT):
    path = tool_path(name)
    if not os.path.exists(path):
        raise AssertionError("%s is not built (%s)" % (name, path))
    p = subprocess.run([path] + [str(a) for a in args], stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                       timeout=timeout)
    lines = [json.loads(l) for l in p.stdout.decode().splitlines() if l.strip()]
    return p.returncode, lines, p.stderr.decode()


class TempDirTest(unittest.TestCase):
    def setUp(self):
        self._tmp = tempfile.TemporaryDirectory(prefix="ardrone_nav_tools_cli_")
        self.tmp = self._tmp.name

    def tearDown(self):
        self._tmp.cleanup()

    def write(self, name, data):
        path = os.path.join(self.tmp, name)
        with open(path, "wb") as f:
            f.write(data)
        return path


# ----- navdata_dump ------------------------------------------------------------------------------------------

class NavdataDumpFile(TempDirTest):
    def test_help(self):
        for name in ("navdata_dump", "pave_dump"):
            p = subprocess.run([tool_path(name), "--help"], stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                               timeout=RUN_TIMEOUT)
            self.assertEqual(p.returncode, 0, name)
            self.assertIn(b"usage:", p.stdout)

    def test_usage_errors_exit_1(self):
        for args in ([], ["--count", "x", "f"], ["--bogus"], ["--pcap"], ["a", "--live", "1.2.3.4"]):
            code, _, err = run_tool("navdata_dump", *args)
            self.assertEqual(code, 1, args)
            self.assertIn("navdata_dump:", err)

    def test_bootstrap_is_the_doc_packet(self):
        self.assertEqual(navdata_packet(0x4F800C10, 1, []), BOOTSTRAP)

    def test_raw_packets_back_to_back(self):
        demo = navdata_packet(STATE_DEMO | 1, 2, [demo_option(), time_option(12, 345678)], vision=1)
        path = self.write("navdata.bin", BOOTSTRAP + demo + navdata_packet(STATE_DEMO, 3, [demo_option(altitude=-5)]))
        code, lines, err = run_tool("navdata_dump", path)
        self.assertEqual(code, 0, err)
        self.assertEqual(len(lines), 3)

        boot = lines[0]
        self.assertEqual(boot["source"], {"file": path, "offset": 0})
        self.assertEqual(boot["size"], 24)
        self.assertEqual(boot["header"]["ardrone_state"], 0x4F800C10)
        self.assertEqual(boot["header"]["sequence"], 1)
        self.assertTrue(boot["state"]["navdata_bootstrap"])
        self.assertTrue(boot["state"]["navdata_demo"])
        self.assertFalse(boot["state"]["command_ack"])
        self.assertEqual(len(boot["state"]), 32)
        self.assertEqual(boot["checksum"], {"value": 0x2A6, "offset": 16})
        self.assertEqual(boot["options"], {})

        d = lines[1]
        self.assertEqual(d["source"]["offset"], 24)
        self.assertEqual(d["header"]["sequence"], 2)
        self.assertEqual(d["header"]["vision_defined"], 1)
        self.assertTrue(d["state"]["flying"])
        self.assertEqual(d["present"], ["demo", "time"])
        demo_raw = d["options"]["demo"]["raw"]
        demo_si = d["options"]["demo"]["si"]
        self.assertEqual(demo_raw["ctrl_state"], 2 << 16)
        self.assertEqual(demo_raw["vbat_flying_percentage"], 87)
        self.assertEqual(demo_raw["theta"], 1500.0)
        self.assertEqual(demo_raw["phi"], -2500.0)
        self.assertEqual(demo_raw["altitude"], 1234)
        self.assertEqual(demo_raw["vx"], 100.5)
        self.assertEqual(demo_raw["num_frames"], 42)
        self.assertEqual(len(demo_raw["detection_camera_rot"]), 9)
        self.assertAlmostEqual(demo_si["theta_rad"], 1500.0 * math.pi / 180000.0, places=12)
        self.assertAlmostEqual(demo_si["psi_rad"], math.pi / 2, places=12)
        self.assertAlmostEqual(demo_si["altitude_m"], 1.234, places=12)
        self.assertAlmostEqual(demo_si["vy_m_s"], -0.20025, places=12)
        derived = d["options"]["demo"]["derived"]
        self.assertEqual(derived["ctrl_state_name"], "landed")
        self.assertEqual(derived["ardrone_autonomy"]["rotY"], -1.5)   # -theta / 1000
        self.assertEqual(derived["ardrone_autonomy"]["vy"], 200.25)   # -vy
        self.assertEqual(derived["ardrone_autonomy"]["state"], 2)
        self.assertEqual(d["options"]["time"]["raw"]["time"], (12 << 21) | 345678)
        self.assertAlmostEqual(d["options"]["time"]["si"]["time_s"], 12.345678, places=9)
        self.assertEqual(lines[2]["options"]["demo"]["si"]["altitude_m"], -0.005)

    def test_count_stops_early(self):
        path = self.write("n.bin", b"".join(navdata_packet(0, s, [demo_option()]) for s in range(1, 6)))
        code, lines, err = run_tool("navdata_dump", path, "--count", 2)
        self.assertEqual(code, 0, err)
        self.assertEqual([l["header"]["sequence"] for l in lines], [1, 2])

    def test_bad_checksum_names_the_offset_and_the_rest_is_decoded(self):
        bad = navdata_packet(STATE_DEMO, 2, [demo_option(), time_option(1, 2)], corrupt_checksum=True)
        good = navdata_packet(STATE_DEMO, 3, [demo_option()])
        path = self.write("bad.bin", BOOTSTRAP + bad + good)
        checksum_at = 24 + 16 + 148 + 8  # the bad packet's checksum option, in the file
        code, lines, err = run_tool("navdata_dump", path)
        self.assertEqual(code, 2)
        self.assertEqual([l["header"]["sequence"] for l in lines], [1, 3])
        self.assertIn("byte offset %d" % checksum_at, err)
        self.assertIn("checksum", err.lower())

        code, lines, err = run_tool("navdata_dump", path, "--strict")
        self.assertEqual(code, 2)
        self.assertEqual([l["header"]["sequence"] for l in lines], [1])

    def test_garbage_between_packets_is_skipped_and_reported(self):
        path = self.write("junk.bin", BOOTSTRAP + b"garbage!" + BOOTSTRAP)
        code, lines, err = run_tool("navdata_dump", path)
        self.assertEqual(code, 2)
        self.assertEqual(len(lines), 2)
        self.assertEqual(lines[1]["source"]["offset"], 32)
        self.assertIn("byte offset 24", err)
        self.assertIn("bad_magic", err)

    def test_truncated_last_packet(self):
        packet = navdata_packet(STATE_DEMO, 2, [demo_option()])
        path = self.write("cut.bin", BOOTSTRAP + packet[:100])
        code, lines, err = run_tool("navdata_dump", path)
        self.assertEqual(code, 2)
        self.assertEqual(len(lines), 1)
        self.assertIn("byte offset 40", err)  # the demo option that runs past the end
        self.assertIn("option_overrun", err)

    def test_unknown_tags_are_skipped_by_size(self):
        path = self.write("new.bin", navdata_packet(0, 1, [demo_option(), option(99, bytes(8))]))
        code, lines, err = run_tool("navdata_dump", path)
        self.assertEqual(code, 0, err)
        self.assertEqual(lines[0]["unknown_options"], 1)
        self.assertIn("demo", lines[0]["options"])

    def test_missing_and_empty_files(self):
        code, _, err = run_tool("navdata_dump", os.path.join(self.tmp, "nope.bin"))
        self.assertEqual(code, 1)
        self.assertIn("nope.bin", err)
        code, _, err = run_tool("navdata_dump", self.write("empty.bin", b""))
        self.assertEqual(code, 2)


class NavdataDumpPcap(TempDirTest):
    def capture(self, linktype, wrap, reverse=False):
        full = full_packet(7)
        frags = fragments(DRONE, CLIENT, 17, udp(5554, 40001, full), ident=0x1234)
        self.assertEqual([len(f) for f in frags], [1500, 20 + 2128 - 1480])
        if reverse:
            frags.reverse()
        packets = [
            ipv4(CLIENT, DRONE, 17, udp(40001, 5554, b"\x01\x00\x00\x00"), ident=1),       # the trigger
            ipv4(CLIENT, DRONE, 17, udp(40002, 5556, b"AT*COMWDG=1\r"), ident=2),          # AT traffic
            ipv4(DRONE, CLIENT, 17, udp(5554, 40001, BOOTSTRAP), ident=3),
        ] + frags
        return self.write("nav.pcap", pcap(linktype, [wrap(p) for p in packets])), full

    def check_full(self, lines):
        self.assertEqual(len(lines), 2)
        self.assertEqual(lines[0]["size"], 24)
        full = lines[1]
        self.assertEqual(full["size"], 2120)
        self.assertEqual(full["source"]["ip_fragments"], 2)
        self.assertEqual(full["source"]["src"], "192.168.1.1:5554")
        self.assertEqual(full["source"]["dst"], "192.168.1.2:40001")
        self.assertEqual(full["source"]["record"], 5)
        self.assertEqual(full["header"]["sequence"], 7)
        self.assertEqual(len(full["present"]), 28)
        self.assertEqual(full["options"]["demo"]["raw"]["altitude"], 1234)
        self.assertAlmostEqual(full["options"]["time"]["si"]["time_s"], 12.345678, places=9)
        self.assertIn("phys_accs_m_s2", full["options"]["phys_measures"]["si"])
        self.assertEqual(full["checksum"]["offset"], 2112)

    def test_fragmented_full_mode_packet_over_ethernet(self):
        path, _ = self.capture(1, ethernet)
        code, lines, err = run_tool("navdata_dump", "--pcap", path)
        self.assertEqual(code, 0, err)
        self.check_full(lines)

    def test_fragments_reversed_over_linux_sll(self):
        path, _ = self.capture(113, linux_sll, reverse=True)
        code, lines, err = run_tool("navdata_dump", "--pcap", path)
        self.assertEqual(code, 0, err)
        self.check_full(lines)

    def test_other_ports(self):
        path, _ = self.capture(101, lambda p: p)  # LINKTYPE_RAW
        code, lines, err = run_tool("navdata_dump", "--pcap", path, "--port", 40002)
        self.assertEqual(code, 2)  # the AT datagram (source port 40002) is no navdata packet
        self.assertEqual(lines, [])
        self.assertIn("pcap record 2", err)
        self.assertIn("too_short", err)
        code, lines, err = run_tool("navdata_dump", "--pcap", path, "--port", 7777)
        self.assertEqual(code, 0, err)
        self.assertEqual(lines, [])
        self.assertIn("no UDP datagram from source port 7777", err)

    def test_damaged_packet_in_a_capture_names_the_record(self):
        bad = bytearray(navdata_packet(STATE_DEMO, 2, [demo_option()]))
        bad[30] ^= 0xFF
        frames = [ethernet(ipv4(DRONE, CLIENT, 17, udp(5554, 40001, bytes(bad)), ident=9)),
                  ethernet(ipv4(DRONE, CLIENT, 17, udp(5554, 40001, BOOTSTRAP), ident=10))]
        path = self.write("bad.pcap", pcap(1, frames))
        code, lines, err = run_tool("navdata_dump", "--pcap", path)
        self.assertEqual(code, 2)
        self.assertEqual(len(lines), 1)
        self.assertIn("pcap record 1", err)
        self.assertIn("navdata byte 164", err)  # the checksum option

    def test_not_a_capture(self):
        code, _, err = run_tool("navdata_dump", "--pcap", self.write("x.pcap", b"not a capture at all, no"))
        self.assertEqual(code, 1)
        self.assertIn("x.pcap", err)


class FakeDrone:
    """Navdata and AT sockets of a drone on 127.0.0.1: bootstrap until CONFIG, the ACK bit, CTRL 5 clears it."""

    def __init__(self):
        self.nav = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.nav.bind(("127.0.0.1", 0))
        self.at = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.at.bind(("127.0.0.1", 0))
        self.nav.settimeout(0.01)
        self.at.settimeout(0.01)
        self.navdata_port = self.nav.getsockname()[1]
        self.at_port = self.at.getsockname()[1]
        self.triggers, self.at_datagrams = [], []
        self.state = 0x4F800C10  # bootstrap, as the doc's packet
        self.demo = None
        self.stop = threading.Event()
        self.thread = threading.Thread(target=self.serve, daemon=True)

    def __enter__(self):
        self.thread.start()
        return self

    def __exit__(self, *exc):
        self.stop.set()
        self.thread.join(5)
        self.nav.close()
        self.at.close()

    def serve(self):
        client, seq, last = None, 1, 0.0
        while not self.stop.is_set():
            try:
                data, addr = self.nav.recvfrom(4096)
                self.triggers.append(data)
                client = addr
            except socket.timeout:
                pass
            try:
                data, _ = self.at.recvfrom(4096)
                self.at_datagrams.append(data)
                for cmd in data.decode("ascii", "replace").replace("\n", "\r").split("\r"):
                    if cmd.startswith("AT*CONFIG=") and "general:navdata_demo" in cmd:
                        self.demo = '"TRUE"' in cmd
                        self.state |= STATE_ACK
                        self.state &= ~STATE_BOOTSTRAP
                        self.state = (self.state | STATE_DEMO) if self.demo else (self.state & ~STATE_DEMO)
                    elif cmd.startswith("AT*CTRL=") and cmd.endswith(",5,0"):
                        self.state &= ~STATE_ACK
            except socket.timeout:
                pass
            now = time.monotonic()
            if client is not None and now - last > 0.02:
                opts = [] if self.state & STATE_BOOTSTRAP else [demo_option()]
                self.nav.sendto(navdata_packet(self.state, seq, opts), client)
                seq += 1
                last = now


class NavdataDumpLive(TempDirTest):
    def test_sends_only_the_trigger(self):
        with FakeDrone() as drone:
            code, lines, err = run_tool("navdata_dump", "--live", "127.0.0.1", "--port", drone.navdata_port,
                                        "--at-port", drone.at_port, "--count", 5, "--timeout", 10)
        self.assertEqual(code, 0, err)
        self.assertEqual(len(lines), 5)
        self.assertEqual(drone.triggers[0], b"\x01\x00\x00\x00")
        self.assertEqual(drone.at_datagrams, [])
        self.assertTrue(all(l["state"]["navdata_bootstrap"] for l in lines))
        self.assertEqual(lines[0]["source"]["from"], "127.0.0.1:%d" % drone.navdata_port)

    def test_configure_full_does_the_ack_handshake(self):
        with FakeDrone() as drone:
            code, lines, err = run_tool("navdata_dump", "--live", "127.0.0.1", "--port", drone.navdata_port,
                                        "--at-port", drone.at_port, "--configure", "full", "--count", 12,
                                        "--timeout", 10)
        self.assertEqual(code, 0, err)
        self.assertEqual(len(lines), 12)
        sent = b"".join(drone.at_datagrams).decode()
        self.assertIn('AT*CONFIG=1,"general:navdata_demo","FALSE"\r', sent)
        self.assertIn("AT*CTRL=2,5,0\r", sent)
        self.assertFalse(drone.demo)
        self.assertTrue(any(l["state"]["command_ack"] for l in lines))
        self.assertFalse(lines[-1]["state"]["command_ack"])
        self.assertIn("demo", lines[-1]["options"])

    def test_times_out_without_a_drone(self):
        silent = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        silent.bind(("127.0.0.1", 0))
        try:
            start = time.monotonic()
            code, lines, err = run_tool("navdata_dump", "--live", "127.0.0.1", "--port", silent.getsockname()[1],
                                        "--count", 1, "--timeout", 0.5)
            self.assertLess(time.monotonic() - start, 5)
        finally:
            silent.close()
        self.assertEqual(code, 1)
        self.assertEqual(lines, [])
        self.assertIn("timed out", err)


# ----- pave_dump ---------------------------------------------------------------------------------------------

def pave_stream(count=5, first=100):
    frames, at = [], 0
    for i in range(count):
        payload = fake_access_unit(10 + 7 * i)
        f = pave_frame(first + i, payload, frame_type=1 if i == 0 else 3, header_size=68 if i == 2 else 64,
                       position=at)
        frames.append(f)
        at += len(payload)
    return frames


class PaveDumpFile(TempDirTest):
    def test_header_fields_and_offsets(self):
        frames = pave_stream()
        path = self.write("video.pave", b"".join(frames))
        code, lines, err = run_tool("pave_dump", path)
        self.assertEqual(code, 0, err)
        self.assertEqual(len(lines), 5)
        offsets = [sum(len(f) for f in frames[:i]) for i in range(5)]
        self.assertEqual([l["offset"] for l in lines], offsets)
        h = lines[0]["header"]
        self.assertEqual(h["signature"], "PaVE")
        self.assertEqual(h["version"], 2)
        self.assertEqual(h["video_codec"], 4)
        self.assertEqual(h["header_size"], 64)
        self.assertEqual(h["payload_size"], 16)
        self.assertEqual((h["encoded_width"], h["encoded_height"]), (640, 368))
        self.assertEqual((h["display_width"], h["display_height"]), (640, 360))
        self.assertEqual(h["frame_number"], 100)
        self.assertEqual(h["frame_type"], 1)
        self.assertEqual(h["frame_type_name"], "IDR")
        self.assertEqual(h["advertised_size"], 16)
        self.assertEqual(lines[2]["header"]["header_size"], 68)
        self.assertEqual(lines[3]["header"]["frame_type_name"], "P")
        self.assertEqual(lines[4]["header"]["stream_position"], 16 + 23 + 30 + 37)
        self.assertEqual(lines[0]["nal"]["units"], 1)
        self.assertFalse(lines[0]["nal"]["idr_slice"])

    def test_garbage_is_reported_with_its_offset(self):
        frames = pave_stream(3)
        path = self.write("junk.pave", frames[0] + b"0123456789" + frames[1] + frames[2])
        code, lines, err = run_tool("pave_dump", path)
        self.assertEqual(code, 2)
        self.assertEqual([l["header"]["frame_number"] for l in lines], [100, 101, 102])
        self.assertEqual(lines[1]["offset"], len(frames[0]) + 10)
        self.assertIn("byte offset %d" % len(frames[0]), err)

        code, lines, err = run_tool("pave_dump", path, "--strict")
        self.assertEqual(code, 2)
        self.assertLess(len(lines), 3)

    def test_stream_cut_inside_a_frame(self):
        frames = pave_stream(2)
        path = self.write("cut.pave", frames[0] + frames[1][:40])
        code, lines, err = run_tool("pave_dump", path)
        self.assertEqual(code, 2)
        self.assertEqual(len(lines), 1)
        self.assertIn("byte offset %d" % len(frames[0]), err)

    def test_bad_header_size(self):
        bad = bytearray(pave_stream(1)[0])
        struct.pack_into("<H", bad, 6, 12)  # header_size 12 < 64
        good = pave_stream(1, first=7)[0]
        path = self.write("bad.pave", bytes(bad) + good)
        code, lines, err = run_tool("pave_dump", path)
        self.assertEqual(code, 2)
        self.assertEqual([l["header"]["frame_number"] for l in lines], [7])
        self.assertIn("byte offset 0", err)


class PaveDumpPcap(TempDirTest):
    def test_reordered_and_retransmitted_segments(self):
        stream = b"".join(pave_stream(6))
        isn = 0xFFFFFF00  # the sequence numbers wrap inside the stream
        cuts = list(range(0, len(stream), 50)) + [len(stream)]
        segments = [(cuts[i], stream[cuts[i]:cuts[i + 1]]) for i in range(len(cuts) - 1)]
        order = segments[:]
        order[1], order[2] = order[2], order[1]  # reordered
        order.insert(4, segments[3])             # retransmitted
        packets = [ipv4(DRONE, CLIENT, 6, tcp(5555, 40003, isn, TCP_SYN | TCP_ACK, b""))]
        for i, (off, data) in enumerate(order):
            packets.append(ipv4(DRONE, CLIENT, 6, tcp(5555, 40003, isn + 1 + off, TCP_ACK | TCP_PSH, data), ident=i))
            packets.append(ipv4(CLIENT, DRONE, 6, tcp(40003, 5555, 1, TCP_ACK, b"", ack=isn + 1 + off)))
        packets.append(ipv4(DRONE, CLIENT, 6, tcp(5555, 40003, isn + 1 + len(stream), TCP_FIN | TCP_ACK, b"")))
        path = self.write("video.pcap", pcap(1, [ethernet(p) for p in packets]))
        code, lines, err = run_tool("pave_dump", "--pcap", path)
        self.assertEqual(code, 0, err)
        self.assertEqual([l["header"]["frame_number"] for l in lines], list(range(100, 106)))
        self.assertEqual([l["offset"] for l in lines], [o for o, _ in split_pave(stream)[0]])
        self.assertEqual(lines[0]["source"]["src"], "192.168.1.1:5555")

    def test_missing_segment_is_a_gap(self):
        stream = b"".join(pave_stream(4))
        frame_offsets = [o for o, _ in split_pave(stream)[0]]
        lost_from = frame_offsets[1] + 20  # inside frame 101
        lost_to = lost_from + 10
        pieces = [(0, stream[:lost_from]), (lost_to, stream[lost_to:])]
        packets = [ipv4(DRONE, CLIENT, 6, tcp(5555, 40003, 999, TCP_SYN, b""))]
        packets += [ipv4(DRONE, CLIENT, 6, tcp(5555, 40003, 1000 + off, TCP_ACK, data)) for off, data in pieces]
        path = self.write("gap.pcap", pcap(1, [ethernet(p) for p in packets]))
        code, lines, err = run_tool("pave_dump", "--pcap", path)
        self.assertEqual(code, 2)
        self.assertEqual([l["header"]["frame_number"] for l in lines], [100, 102, 103])
        self.assertEqual([l["offset"] for l in lines], [frame_offsets[0], frame_offsets[2], frame_offsets[3]])
        self.assertIn("stream byte %d" % lost_from, err)
        self.assertIn("10 bytes", err)
        self.assertIn("pcap record 3", err)


class PaveDumpLive(TempDirTest):
    def test_live_from_a_fake_drone(self):
        server = socket.socket(socket.AF_INET, socket.SOCK_STREAM)
        server.bind(("127.0.0.1", 0))
        server.listen(1)
        server.settimeout(10)
        stream = b"".join(pave_stream(8))

        def serve():
            try:
                conn, _ = server.accept()
            except socket.timeout:
                return
            with conn:
                for i in range(0, len(stream), 37):  # arbitrary chunks, like TCP
                    try:
                        conn.sendall(stream[i:i + 37])
                    except OSError:
                        return
                    time.sleep(0.002)
                time.sleep(0.5)

        t = threading.Thread(target=serve, daemon=True)
        t.start()
        try:
            code, lines, err = run_tool("pave_dump", "--live", "127.0.0.1", "--port", server.getsockname()[1],
                                        "--count", 5, "--timeout", 10)
        finally:
            t.join(10)
            server.close()
        self.assertEqual(code, 0, err)
        self.assertEqual([l["header"]["frame_number"] for l in lines], list(range(100, 105)))


class WithCodecSelfcheck(TempDirTest):
    """A real H.264 stream and navdata over loopback from the core's drone-side self-check tool."""

    def setUp(self):
        super().setUp()
        path = tool_path("codec_selfcheck")
        if not os.path.exists(path):
            self.skipTest("codec_selfcheck is not built")
        ports_file = os.path.join(self.tmp, "ports.json")
        self.proc = subprocess.Popen([path, "--seconds", "30", "--ports-file", ports_file],
                                     stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        deadline = time.monotonic() + 20
        self.ports = None
        while time.monotonic() < deadline and self.ports is None:
            try:
                with open(ports_file) as f:
                    self.ports = json.load(f)
            except (OSError, ValueError):
                if self.proc.poll() is not None:
                    break
                time.sleep(0.05)
        if self.ports is None:
            self.tearDown()
            self.fail("codec_selfcheck did not start")

    def tearDown(self):
        if getattr(self, "proc", None) is not None and self.proc.poll() is None:
            self.proc.terminate()
            try:
                self.proc.wait(10)
            except subprocess.TimeoutExpired:
                self.proc.kill()
                self.proc.wait()
        super().tearDown()

    def test_navdata_demo_mode(self):
        code, lines, err = run_tool("navdata_dump", "--live", "127.0.0.1", "--port", self.ports["navdata_port"],
                                    "--at-port", self.ports["at_port"], "--configure", "demo", "--count", 30,
                                    "--timeout", 15)
        self.assertEqual(code, 0, err)
        self.assertEqual(len(lines), 30)
        self.assertIn("demo", lines[-1]["options"])
        self.assertTrue(lines[-1]["state"]["navdata_demo"])

    def test_video_decoded_live_and_from_a_recorded_stream(self):
        out = os.path.join(self.tmp, "live")
        code, lines, err = run_tool("pave_dump", "--live", "127.0.0.1", "--port", self.ports["video_port"],
                                    "--count", 45, "--timeout", 20, "--decode", out)
        self.assertEqual(code, 0, err)
        self.assertEqual(len(lines), 45)  # more than one IDR period: at least one IDR, so pictures
        pictures = [l for l in lines if l["decode"]["status"] == "picture"]
        self.assertTrue(pictures, [l["decode"] for l in lines])
        for l in pictures:
            self.assertTrue(os.path.exists(l["decode"]["png"]))
            self.assertEqual(os.path.basename(l["decode"]["png"]), "frame_%06d.png" % l["header"]["frame_number"])
            self.assertEqual((l["decode"]["width"], l["decode"]["height"]), (640, 360))

        # Record the raw stream ourselves, cut it at a frame boundary, and decode the file.
        raw = b""
        with socket.create_connection(("127.0.0.1", self.ports["video_port"]), timeout=10) as s:
            s.settimeout(10)
            deadline = time.monotonic() + 20
            while time.monotonic() < deadline and len(split_pave(raw)[0]) < 40:
                chunk = s.recv(65536)
                if not chunk:
                    break
                raw += chunk
        frames, end = split_pave(raw)
        self.assertGreaterEqual(len(frames), 40)
        path = self.write("recorded.pave", raw[:end])
        out2 = os.path.join(self.tmp, "file")
        code, lines, err = run_tool("pave_dump", path, "--decode", out2)
        self.assertEqual(code, 0, err)
        self.assertEqual([l["offset"] for l in lines], [o for o, _ in frames])
        self.assertTrue(any(l["decode"]["status"] == "picture" for l in lines))
        self.assertTrue(os.listdir(out2))


def main():
    global TOOLS_DIR
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--tools-dir", required=True, help="directory holding navdata_dump and pave_dump")
    args, rest = parser.parse_known_args()
    TOOLS_DIR = os.path.abspath(args.tools_dir)
    unittest.main(argv=[sys.argv[0]] + rest, verbosity=2)


if __name__ == "__main__":
    main()
