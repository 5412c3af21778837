# SPDX-FileCopyrightText: 2026 snet_ros contributors
# SPDX-License-Identifier: Apache-2.0
"""MavlinkPoseReader: receipt and boot time bases, GLOBAL_POSITION_INT, a real UDP stream."""

import math
import socket
import threading
import time

from pymavlink import mavutil
from pymavlink.dialects.v20 import common as mav
import pytest

from snet_ros.io.mavlink import MavlinkPoseReader

LAT0, LON0 = 47.3977420, 8.5455940      # degrees


def _free_udp_port():
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as sock:
        sock.bind(('127.0.0.1', 0))
        return sock.getsockname()[1]


class Clock:
    """A receiving clock the test sets by hand, in nanoseconds."""

    def __init__(self, t_ns):
        self.t_ns = t_ns

    def __call__(self):
        return self.t_ns


@pytest.fixture
def make_reader():
    readers = []

    def make(clock, **kw):
        reader = MavlinkPoseReader(f'udpin:127.0.0.1:{_free_udp_port()}', lambda p: None,
                                   clock, **kw)
        readers.append(reader)
        return reader

    yield make
    for reader in readers:
        reader._conn.close()    # never started: only the socket to close


def _attitude(boot_ms, yaw):
    return mav.MAVLink_attitude_message(boot_ms, 0.0, 0.0, yaw, 0.0, 0.0, 0.0)


def _local(boot_ms, north, east, down):
    return mav.MAVLink_local_position_ned_message(boot_ms, north, east, down, 0.0, 0.0, 0.0)


def _global(boot_ms, lat, lon, rel_alt_m, hdg_deg=None):
    hdg = 65535 if hdg_deg is None else int(round(hdg_deg * 100))
    return mav.MAVLink_global_position_int_message(
        boot_ms, int(round(lat * 1e7)), int(round(lon * 1e7)), 0, int(round(rel_alt_m * 1e3)),
        0, 0, 0, hdg)


def test_default_time_base_is_receipt_with_the_offset_of_the_first_message(make_reader):
    clock = Clock(5_000_000_000)
    reader = make_reader(clock)
    assert reader.time_base == 'receipt'
    assert reader.handle(_attitude(1_000, 0.0)) is None
    first = reader.handle(_local(1_000, 0.0, 0.0, -1.0))
    assert first.t_ns == 5_000_000_000          # receipt time of the first stamped message
    clock.t_ns += 7_000_000_000                 # a late delivery does not move later poses
    later = reader.handle(_local(1_500, 0.0, 0.0, -1.0))
    assert later.t_ns == 5_500_000_000          # 500 ms of autopilot time later
    # An autopilot reboot (time_boot_ms goes back) re-anchors on the receiving clock.
    rebooted = reader.handle(_local(200, 0.0, 0.0, -1.0))
    assert rebooted.t_ns == clock.t_ns
    assert reader.handle(_local(700, 0.0, 0.0, -1.0)).t_ns == clock.t_ns + 500_000_000


def test_boot_time_base_adds_the_offset(make_reader):
    reader = make_reader(Clock(0), time_base='boot', offset_s=1000.0)
    reader.handle(_attitude(250, 0.0))
    assert reader.handle(_local(250, 0.0, 0.0, 0.0)).t_ns == 1000_250_000_000


def test_local_position_ned_becomes_an_enu_pose(make_reader):
    reader = make_reader(Clock(0))
    assert reader.handle(_local(10, 1.0, 2.0, -3.0)) is None   # no yaw yet
    assert reader.counts['no_yaw'] == 1
    reader.handle(_attitude(10, 0.0))                            # facing north
    pose = reader.handle(_local(20, 1.0, 2.0, -3.0))
    assert (pose.x, pose.y, pose.z) == pytest.approx((2.0, 1.0, 3.0))   # east, north, up
    assert pose.yaw == pytest.approx(math.pi / 2)                # ENU yaw of north
    assert reader.counts['LOCAL_POSITION_NED'] == 2 and reader.counts['ATTITUDE'] == 1


def test_global_position_int_is_a_local_offset_from_the_first_fix(make_reader):
    reader = make_reader(Clock(0))
    first = reader.handle(_global(100, LAT0, LON0, 2.5, hdg_deg=90.0))
    # The first fix is the origin; hdg gives the yaw while no ATTITUDE has come (east).
    assert (first.x, first.y, first.z) == pytest.approx((0.0, 0.0, 2.5))
    assert first.yaw == pytest.approx(0.0, abs=1e-12)
    # 1e-4 degrees of latitude north and of longitude east, 1.5 m up.
    moved = reader.handle(_global(200, LAT0 + 1e-4, LON0 + 1e-4, 4.0))
    north = math.radians(1e-4) * 6378137.0
    east = north * math.cos(math.radians(LAT0))
    assert moved.y == pytest.approx(north, rel=1e-3)             # about 11.1 m
    assert moved.x == pytest.approx(east, rel=1e-3)              # about 7.5 m
    assert moved.z == pytest.approx(4.0)
    # ATTITUDE overrides the heading; once LOCAL_POSITION_NED is seen it is preferred.
    reader.handle(_attitude(250, math.pi))                       # facing south
    assert reader.handle(_global(300, LAT0, LON0, 1.0)).yaw == pytest.approx(-math.pi / 2)
    assert reader.handle(_local(400, 5.0, 0.0, -1.0)).y == pytest.approx(5.0)
    assert reader.handle(_global(500, LAT0, LON0, 1.0)) is None
    assert reader.counts['GLOBAL_POSITION_INT'] == 4


def test_global_position_int_without_heading_waits_for_attitude(make_reader):
    reader = make_reader(Clock(0))
    assert reader.handle(_global(100, LAT0, LON0, 1.0)) is None
    assert reader.counts['no_yaw'] == 1


def test_reader_thread_reads_a_real_udp_stream_on_receipt_time():
    port = _free_udp_port()
    poses, got_all = [], threading.Event()

    def on_pose(pose):
        poses.append(pose)
        if len(poses) >= 5:
            got_all.set()

    reader = MavlinkPoseReader(f'udpin:127.0.0.1:{port}', on_pose, time.monotonic_ns).start()
    sender = mavutil.mavlink_connection(f'udpout:127.0.0.1:{port}', source_system=1)
    try:
        t_start = time.monotonic_ns()
        deadline = time.monotonic() + 30
        k = 0
        # UDP drops what is sent before the reader's socket reads: keep sending until 5 poses.
        while not got_all.is_set() and time.monotonic() < deadline:
            sender.mav.attitude_send(1000 + 100 * k, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0)
            sender.mav.global_position_int_send(1000 + 100 * k, int(LAT0 * 1e7),
                                                int(LON0 * 1e7), 0, 1000 + 10 * k, 0, 0, 0,
                                                65535)
            k += 1
            got_all.wait(0.05)
        t_end = time.monotonic_ns()
    finally:
        reader.stop()
        sender.close()
    assert got_all.is_set(), reader.counts
    # Receipt time: anchored on the receiving clock while the test ran, then autopilot steps.
    assert t_start <= poses[0].t_ns <= t_end
    steps = [b.t_ns - a.t_ns for a, b in zip(poses, poses[1:])]
    assert all(step > 0 and step % 100_000_000 == 0 for step in steps), steps
    assert all(p.z >= 1.0 for p in poses) and reader.counts['GLOBAL_POSITION_INT'] >= 5
