"""The CDR forms of the per-step messages equal rclpy's serialization both ways."""

import numpy as np
import pytest

pytestmark = pytest.mark.ros

from rclpy.serialization import deserialize_message, serialize_message  # noqa: E402

from shepherd_sim import conversions  # noqa: E402


def random_state(rng, n, m, frame="world"):
    return conversions.SwarmArrays(
        stamp_ns=int(rng.integers(0, 10**12)),
        episode=int(rng.integers(0, 9)),
        step=int(rng.integers(0, 10**6)),
        t=float(rng.uniform(0, 300)),
        herder_ids=rng.permutation(n),
        herder_active=rng.random(n) < 0.7,
        herders=rng.normal(scale=20, size=(n, 2)),
        targets=rng.normal(scale=20, size=(m, 2)),
        chi=float(rng.random()),
        herder_yaw=rng.uniform(-3.2, 3.2, size=n) if rng.random() < 0.5 else None,
        target_yaw=rng.uniform(-3.2, 3.2, size=m) if m and rng.random() < 0.5 else None,
        target_ids=rng.permutation(m) + 3 if m and rng.random() < 0.5 else None,
        target_active=rng.random(m) < 0.7 if m and rng.random() < 0.5 else None,
    )


@pytest.mark.parametrize("n, m, frame", [(10, 100, "world"), (1, 1, "w"), (3, 0, "a_longer_frame_id"), (0, 5, "")])
def test_swarm_state_bytes_read_like_the_message(n, m, frame):
    rng = np.random.default_rng(n * 1000 + m)
    state = random_state(rng, n, m)
    data = serialize_message(conversions.swarm_state_msg(state, frame))
    from shepherd_msgs.msg import SwarmState

    want = conversions.swarm_arrays(deserialize_message(data, SwarmState))
    got = conversions.swarm_arrays_cdr(data)
    for field in ("stamp_ns", "episode", "step", "t", "chi"):
        assert getattr(got, field) == getattr(want, field)
    for field in ("herder_ids", "herder_active", "herders", "targets"):
        a, b = getattr(got, field), getattr(want, field)
        assert a.dtype == b.dtype and a.shape == b.shape and np.array_equal(a, b)
    assert np.array_equal(got.yaw(), want.yaw()) and np.array_equal(got.yaw(), state.yaw())
    for a in (got.target_yaw, want.target_yaw):  # robot targets' headings, None for points
        assert (a is None) == (state.target_yaw is None) and (a is None or np.array_equal(a, state.target_yaw))
    for name, dtype in (("target_ids", np.int64), ("target_active", bool)):  # None: the defaults
        sent = getattr(state, name)
        for a in (getattr(got, name), getattr(want, name)):
            assert (a is None) == (sent is None) and (a is None or (a.dtype == dtype and np.array_equal(a, sent)))
    assert np.array_equal(got.ids_of_targets(), want.ids_of_targets())
    assert np.array_equal(got.targets_active(), want.targets_active()) and got.targets_active().shape == (m,)


@pytest.mark.parametrize("cut", ["target_yaw", "target_ids"])
def test_swarm_state_bytes_from_before_the_trailing_fields_read_without_them(cut):
    """A SwarmState serialized before target_yaw (the bytes up to chi) or before target_ids existed
    reads with those fields None: points, ids 0 .. M - 1, every target active."""
    rng = np.random.default_rng(5)
    state = random_state(rng, 4, 6)
    yaw = None if cut == "target_yaw" else rng.uniform(-3, 3, 6)
    state = conversions.SwarmArrays(**{**state.__dict__, "target_yaw": yaw, "target_ids": None, "target_active": None})
    data = conversions.swarm_state_cdr(state)
    old = data[: len(data) - (12 if cut == "target_yaw" else 8)]  # the empty sequences' lengths, 4 bytes each
    got = conversions.swarm_arrays_cdr(old)
    assert got.chi == state.chi and np.array_equal(got.targets, state.targets)
    assert (got.target_yaw is None) == (cut == "target_yaw") and got.target_ids is None and got.target_active is None
    assert got.ids_of_targets().tolist() == list(range(6)) and got.targets_active().all()


@pytest.mark.parametrize("n, m, frame", [(10, 100, "world"), (1, 1, "w"), (3, 0, "a_longer_frame_id"), (0, 5, "")])
def test_swarm_state_built_as_bytes_deserializes_to_the_message(n, m, frame):
    """Byte equality with rclpy's serialization would be wrong: rclpy leaves alignment padding uninitialised
    and, with empty sequences, appends bytes after the message."""
    from shepherd_msgs.msg import SwarmState

    rng = np.random.default_rng(n * 7 + m)
    for _ in range(5):
        state = random_state(rng, n, m)
        data = conversions.swarm_state_cdr(state, frame)
        assert deserialize_message(data, SwarmState) == conversions.swarm_state_msg(state, frame)


@pytest.mark.parametrize("frame", ["world", "", "odd", "seven77"])
def test_command_bytes_both_ways(frame):
    from geometry_msgs.msg import TwistStamped

    rng = np.random.default_rng(len(frame))
    for _ in range(20):
        ns, u = int(rng.integers(0, 10**13)), rng.normal(scale=8, size=2)
        data = conversions.command_cdr(ns, u, frame)
        msg = deserialize_message(data, TwistStamped)
        assert (
            conversions.command_of(msg)[0] == ns
            and np.array_equal(conversions.command_of(msg)[1], u)
            and msg.header.frame_id == frame
        )
        ref = serialize_message(conversions.command_msg(conversions.ns_to_stamp(ns), u, frame))
        got_ns, got_u = conversions.command_of_cdr(ref)
        assert got_ns == ns and np.array_equal(got_u, u)


def test_not_cdr_is_a_value_error():
    with pytest.raises(ValueError):
        conversions.command_of_cdr(b"\x00\x00\x00\x00")


@pytest.mark.parametrize("k, frame", [(0, "world"), (1, ""), (5, "odd"), (50, "world")])
def test_herder_commands_bytes_both_ways(k, frame):
    from shepherd_msgs.msg import HerderCommands

    rng = np.random.default_rng(k)
    ns, ids = int(rng.integers(0, 10**13)), rng.permutation(100)[:k]
    linear, angular = rng.normal(scale=8, size=(k, 2)), rng.normal(size=k)
    data = conversions.herder_commands_cdr(ns, ids, linear, angular, frame)
    msg = deserialize_message(data, HerderCommands)
    assert conversions.stamp_to_ns(msg.header.stamp) == ns and msg.header.frame_id == frame
    assert list(msg.herder_ids) == ids.tolist() and list(msg.angular_z) == angular.tolist()
    assert list(msg.linear_x) == linear[:, 0].tolist() and list(msg.linear_y) == linear[:, 1].tolist()
    got_ns, got_ids, got_linear, got_angular = conversions.herder_commands_of_cdr(serialize_message(msg))
    assert got_ns == ns and np.array_equal(got_ids, ids) and np.array_equal(got_linear, linear.reshape(-1, 2))
    assert np.array_equal(got_angular, angular)


def test_clock_bytes():
    from rosgraph_msgs.msg import Clock

    assert deserialize_message(conversions.clock_cdr(12_345_678_901), Clock) == conversions.clock_msg(12_345_678_901)


@pytest.mark.parametrize("k, frame", [(0, "world"), (1, ""), (1000, "world")])
def test_pose_array_bytes_equal_the_view(k, frame):
    from geometry_msgs.msg import PoseArray

    from shepherd_sim import views

    points = np.random.default_rng(k).normal(scale=20, size=(k, 2))
    msg = deserialize_message(conversions.pose_array_cdr(123_456_789_012, points, frame), PoseArray)
    want = views.pose_array(points, conversions.ns_to_stamp(123_456_789_012))
    want.header.frame_id = frame
    assert msg == want


def test_twist_bytes_carry_angular_z():
    from geometry_msgs.msg import Twist, TwistStamped

    data = conversions.command_cdr(5 * 10**9 + 7, np.array([0.2, 0.0]), "world", angular_z=-1.5)
    msg = deserialize_message(data, TwistStamped)
    assert (msg.twist.linear.x, msg.twist.linear.y, msg.twist.angular.z) == (0.2, 0.0, -1.5)
    ns, linear, az = conversions.twist_stamped_of_cdr(serialize_message(msg))
    assert ns == 5 * 10**9 + 7 and linear.tolist() == [0.2, 0.0] and az == -1.5
    plain = deserialize_message(conversions.twist_cdr(np.array([0.1, 0.0]), 2.0), Twist)
    assert (plain.linear.x, plain.linear.y, plain.angular.z) == (0.1, 0.0, 2.0)
