# SPDX-FileCopyrightText: 2026 snet_ros contributors
# SPDX-License-Identifier: Apache-2.0
import math
from types import SimpleNamespace

import numpy as np
import pytest

from snet_ros.io.errors import MotionError, TimeOrderError
from snet_ros.io.motion import (
    Pose,
    PoseTrack,
    motion_delta,
    ned_to_enu,
    pose_from_ned,
    pose_from_odometry,
    stamp_to_ns,
    wrap_angle,
    yaw_from_quaternion,
)


def _quat_yaw(yaw):
    return 0.0, 0.0, math.sin(yaw / 2), math.cos(yaw / 2)


def _odom(sec=3, nanosec=5, x=1.0, y=2.0, z=3.0, q=_quat_yaw(0.3)):
    pos = SimpleNamespace(x=x, y=y, z=z)
    ori = SimpleNamespace(x=q[0], y=q[1], z=q[2], w=q[3])
    return SimpleNamespace(header=SimpleNamespace(stamp=SimpleNamespace(sec=sec, nanosec=nanosec)),
                           pose=SimpleNamespace(pose=SimpleNamespace(position=pos,
                                                                     orientation=ori)))


@pytest.mark.parametrize('yaw', [0.0, 0.5, -2.0, math.pi, 3.0])
def test_yaw_from_quaternion_recovers_a_pure_yaw(yaw):
    assert yaw_from_quaternion(*_quat_yaw(yaw)) == pytest.approx(float(wrap_angle(yaw)))


def test_yaw_from_quaternion_ignores_roll_and_pitch():
    # yaw 0.7 then pitch 0.2 then roll 0.1 (z-y'-x'')
    cy, sy = math.cos(0.35), math.sin(0.35)
    cp, sp = math.cos(0.1), math.sin(0.1)
    cr, sr = math.cos(0.05), math.sin(0.05)
    q = (sr * cp * cy - cr * sp * sy, cr * sp * cy + sr * cp * sy,
         cr * cp * sy - sr * sp * cy, cr * cp * cy + sr * sp * sy)
    assert yaw_from_quaternion(*q) == pytest.approx(0.7)


def test_wrap_angle_maps_into_half_open_interval():
    np.testing.assert_allclose(wrap_angle([math.pi, -math.pi, 3 * math.pi, 0.1 - 2 * math.pi]),
                               [math.pi, math.pi, math.pi, 0.1])


def test_pose_from_odometry_reads_stamp_position_and_yaw():
    pose = pose_from_odometry(_odom())
    assert pose.t_ns == 3_000_000_005
    assert (pose.x, pose.y, pose.z) == (1.0, 2.0, 3.0)
    assert pose.yaw == pytest.approx(0.3)


def test_pose_from_odometry_reads_a_real_nav_msgs_message():
    import nav_msgs.msg as nav_msgs  # ROS wheels are a dependency: a failure, not a skip
    msg = nav_msgs.Odometry()
    msg.header.stamp.sec, msg.header.stamp.nanosec = 7, 9
    msg.pose.pose.position.x = 4.0
    msg.pose.pose.orientation.z, msg.pose.pose.orientation.w = _quat_yaw(-1.0)[2:]
    pose = pose_from_odometry(msg)
    assert pose.t_ns == 7_000_000_009 and pose.x == 4.0 and pose.yaw == pytest.approx(-1.0)


def test_nan_odometry_raises_naming_the_field():
    with pytest.raises(MotionError, match=r'pose\.pose\.position\.y'):
        pose_from_odometry(_odom(y=float('nan')))
    with pytest.raises(MotionError, match=r'pose\.pose\.orientation\.w'):
        pose_from_odometry(_odom(q=(0.0, 0.0, 0.0, float('inf'))))


def test_zero_quaternion_raises():
    with pytest.raises(MotionError, match='no orientation'):
        pose_from_odometry(_odom(q=(0.0, 0.0, 0.0, 0.0)))


def test_ned_to_enu_swaps_axes_and_turns_heading():
    assert ned_to_enu(1.0, 2.0, 3.0, 0.0) == pytest.approx((2.0, 1.0, -3.0, math.pi / 2))
    # facing east in NED (yaw pi/2) is facing +x in ENU (yaw 0)
    assert pose_from_ned(5, 0.0, 0.0, 0.0, math.pi / 2).yaw == pytest.approx(0.0)
    assert stamp_to_ns(SimpleNamespace(sec=1, nanosec=2)) == 1_000_000_002


def test_body_and_world_deltas_differ_for_a_yawed_drone():
    p0 = Pose(0, 0.0, 0.0, 1.0, math.pi / 2)  # facing north (+y)
    p1 = Pose(1, 0.0, 1.0, 1.5, math.pi / 2 + 0.2)  # one metre north, up, turning left
    np.testing.assert_allclose(motion_delta(p0, p1, 'world'), [0.0, 1.0, 0.5, 0.2], atol=1e-12)
    np.testing.assert_allclose(motion_delta(p0, p1, 'body'), [1.0, 0.0, 0.5, 0.2], atol=1e-12)


def test_delta_yaw_takes_the_short_way_across_pi():
    p0, p1 = Pose(0, 0, 0, 0, 3.0), Pose(1, 0, 0, 0, -3.0)
    assert motion_delta(p0, p1)[3] == pytest.approx(2 * math.pi - 6.0)


def test_pose_track_interpolates_position_and_yaw_along_the_short_arc():
    track = PoseTrack(max_gap_ns=10)
    track.add(Pose(0, 0.0, 0.0, 0.0, 3.0))
    track.add(Pose(10, 1.0, 2.0, -1.0, -3.0))
    mid = track.at(5)
    assert (mid.x, mid.y, mid.z) == pytest.approx((0.5, 1.0, -0.5))
    assert mid.yaw == pytest.approx(math.pi)
    assert track.at(0).x == 0.0 and track.at(10).x == 1.0


def test_pose_track_returns_none_outside_its_range_or_across_a_gap():
    track = PoseTrack(max_gap_ns=5)
    for t in (0, 4, 20):
        track.add(Pose(t, float(t), 0.0, 0.0, 0.0))
    assert track.at(-1) is None and track.at(21) is None
    assert track.at(2).x == pytest.approx(2.0)
    assert track.at(10) is None


def test_pose_track_is_bounded_and_drops_out_of_order_poses():
    track = PoseTrack(max_len=3)
    for t in range(10):
        track.add(Pose(t, float(t), 0.0, 0.0, 0.0))
    assert len(track) == 3 and track.span_ns == (7, 9) and track.at(6) is None
    assert not track.add(Pose(9, 0, 0, 0, 0)) and track.n_dropped == 1
    strict = PoseTrack(strict=True)
    strict.add(Pose(5, 0, 0, 0, 0))
    with pytest.raises(TimeOrderError, match='goes back'):
        strict.add(Pose(4, 0, 0, 0, 0))
