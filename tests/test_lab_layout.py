"""The pose bridge's ROS-free parts: the lab layout file, metres <-> a.u., the staleness rules and
the pose messages' CDR form (shepherd_sim.lab_layout, pose_tracking, pose_messages), no ROS needed."""

from __future__ import annotations

import math
import sys
from pathlib import Path

import numpy as np
import pytest
import yaml

try:
    from shepherd_sim import lab_layout, pose_messages, pose_tracking
except ImportError:  # a plain venv without the ROS packages: these modules are pure Python
    sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "ros2_ws" / "src" / "shepherd_sim"))
    from shepherd_sim import lab_layout, pose_messages, pose_tracking

EXAMPLE = Path(__file__).resolve().parent.parent / "config" / "lab_example.yaml"
MS = 1_000_000


def base() -> dict:
    return yaml.safe_load(EXAMPLE.read_text())


def load(tmp_path: Path, raw, params) -> lab_layout.LabLayout:
    path = tmp_path / "lab.yaml"
    path.write_text(raw if isinstance(raw, str) else yaml.safe_dump(raw))
    return lab_layout.load_lab_layout(path, params)


def test_example_layout_loads_with_the_natural_scale(params):
    layout = lab_layout.load_lab_layout(EXAMPLE, params)
    assert layout.frame == "mocap"
    assert layout.scale == pytest.approx(0.22 / 8.0) == lab_layout.natural_scale(0.22, params)
    np.testing.assert_allclose(layout.obstacle_centers, [[0.0, -12.0], [10.0, 8.0]], atol=1e-9)
    assert layout.herder_ids.tolist() == [0, 1, 2] and layout.target_ids.tolist() == [0, 1, 2, 3, 4]
    assert "arena radius R 0.6875 m" in layout.describe(params)


def test_metres_and_au_round_trip(params):
    layout = lab_layout.load_lab_layout(EXAMPLE, params)
    np.testing.assert_allclose(layout.to_au(layout.goal_m), [0.0, 0.0])
    np.testing.assert_allclose(layout.to_au([1.5 + 0.0275, 1.0 - 0.055]), [1.0, -2.0])
    pts = np.random.default_rng(0).normal(0, 20, (7, 2))
    np.testing.assert_allclose(layout.to_au(layout.to_m(pts)), pts, atol=1e-12)


def test_scale_given_and_default(tmp_path, params):
    raw = base()
    raw.pop("robot_max_speed")
    assert load(tmp_path, raw, params).scale == pytest.approx(lab_layout.TURTLEBOT3_BURGER_MAX_SPEED / 8.0)
    raw["scale"] = 0.05
    for o in raw["obstacles"]:
        o["length"], o["width"] = 0.5, 0.05
    assert load(tmp_path, raw, params).scale == 0.05


def test_layout_written_from_au_loads_back(tmp_path, params):
    centers, yaw = np.array([[3.0, -15.0], [-12.0, 9.0]]), np.array([0.2, -1.0])
    raw = lab_layout.lab_layout_dict("lab", 0.04, (2.0, -1.0), centers, yaw, [4, 7], [0, 1, 2], params)
    layout = load(tmp_path, raw, params)
    np.testing.assert_allclose(layout.obstacle_centers, centers, atol=1e-12)
    np.testing.assert_allclose(layout.obstacle_yaw, yaw)
    assert layout.herder_ids.tolist() == [4, 7]


def test_open_field_layout_has_no_obstacles(tmp_path, params):
    raw = base()
    raw["obstacles"] = []
    layout = load(tmp_path, raw, params)
    assert layout.obstacle_centers.shape == (0, 2) and layout.obstacle_yaw.shape == (0,)
    assert layout.obstacles().count == 0


DELETE = object()


def _mutate(raw: dict, where: tuple, value) -> dict:
    """``raw`` with the entry at the key path ``where`` set to ``value`` (or deleted)."""
    *parents, last = where
    node = raw
    for key in parents:
        node = node[key]
    if value is DELETE:
        del node[last]
    else:
        node[last] = value
    return raw


@pytest.mark.parametrize(
    "where, value, message",
    [
        (("colour",), "red", "unknown key 'colour'"),
        (("goal", "z"), 0, "unknown key 'goal.z'"),
        (("obstacles", 0, "height"), 1, "unknown key 'obstacles[0].height'"),
        (("frame",), DELETE, "missing key 'frame'"),
        (("obstacles", 1, "yaw"), DELETE, "missing key 'obstacles[1].yaw'"),
        (("frame",), "", "'frame' must be a non-empty string"),
        (("scale",), 0.03, "give 'scale' (m per a.u.) or 'robot_max_speed' (m/s), not both"),
        (("robot_max_speed",), -1, "'robot_max_speed' must be > 0"),
        (("goal", "x"), "one", "'goal.x' must be a finite number"),
        (("obstacles",), {"x": 1.0}, "'obstacles' must be a list"),
        (("obstacles", 0, "length"), 0.3, "'obstacles[0].length' = 0.3 m disagrees with shepherd.yaml's L = 10"),
        (("obstacles", 1, "width"), 0.05, "'obstacles[1].width' = 0.05 m disagrees with shepherd.yaml's S = 1"),
        (("obstacles", 0, "y"), 0.88, "obstacle 0 at (1.5, 0.88) m overlaps the goal disc"),
        (("herders",), [0, 1, 1], "'herders' repeats ids [1]"),
        (("targets",), [0, -2], "'targets' must hold integer ids >= 0, got -2"),
        (("targets",), [True], "'targets' must hold integer ids >= 0, got True"),
    ],
)
def test_bad_layouts_are_one_line_errors(tmp_path, params, where, value, message):
    with pytest.raises(lab_layout.LabLayoutError) as err:
        load(tmp_path, _mutate(base(), where, value), params)
    text = str(err.value)
    assert message in text and "\n" not in text and str(tmp_path / "lab.yaml") in text


@pytest.mark.parametrize(
    "text, message", [("frame: [\n", "is not valid YAML at line"), ("- 1\n", "must be a mapping"), ("", "got NoneType")]
)
def test_unparsable_layouts(tmp_path, params, text, message):
    with pytest.raises(lab_layout.LabLayoutError, match=message.replace("(", r"\(")):
        load(tmp_path, text, params)
    with pytest.raises(lab_layout.LabLayoutError, match="cannot read lab layout"):
        lab_layout.load_lab_layout(tmp_path / "missing.yaml", params)


def test_quaternion_yaw_round_trip():
    for yaw in np.linspace(-3.1, 3.1, 13):
        assert pose_messages.yaw_of_quaternion(*pose_messages.quaternion_of_yaw(yaw)) == pytest.approx(yaw)
    # a quarter turn about +z, written as mocap drivers do (x, y, z, w)
    assert pose_messages.yaw_of_quaternion(0.0, 0.0, math.sqrt(0.5), math.sqrt(0.5)) == pytest.approx(math.pi / 2)


def test_pose_cdr_round_trip():
    data = pose_messages.pose_stamped_cdr(12 * 10**9 + 345, "mocap", 1.25, -0.5, 0.75)
    assert pose_messages.pose_stamped_of_cdr(data) == pytest.approx(
        pose_messages.PlanarPose(12 * 10**9 + 345, "mocap", 1.25, -0.5, 0.75)
    )
    odom = pose_messages.odometry_cdr(7, "odom", "base_link", 0.1, 0.2, -2.0)
    pose = pose_messages.odometry_of_cdr(odom)
    assert pose.frame_id == "odom" and pose.stamp_ns == 7
    assert (pose.x, pose.y, pose.yaw) == pytest.approx((0.1, 0.2, -2.0))


def tracker(params, stale_s: float = 0.3) -> pose_tracking.PoseTracker:
    return pose_tracking.PoseTracker(lab_layout.load_lab_layout(EXAMPLE, params), stale_s)


def pose(stamp_ms: float, x: float = 1.5, y: float = 1.0, yaw: float = 0.0, frame: str = "mocap"):
    return pose_messages.PlanarPose(round(stamp_ms * MS), frame, x, y, yaw)


def test_targets_must_all_be_seen_and_herders_start_inactive(params):
    t = tracker(params)
    assert t.missing_targets().tolist() == [0, 1, 2, 3, 4]
    for j in range(4):
        t.on_pose("target", j, pose(0), 0)
    assert t.missing_targets().tolist() == [4]
    t.on_pose("target", 4, pose(1, 1.5 + 0.0275), MS)
    assert t.missing_targets().size == 0
    t.on_pose("herder", 1, pose(1, 1.5, 1.0 + 0.055, 0.5), MS)
    s = t.snapshot(2 * MS)
    assert s.herder_active.tolist() == [False, True, False]  # never seen herders are inactive
    np.testing.assert_allclose(s.herders[1], [0.0, 2.0], atol=1e-12)
    assert s.herder_yaw[1] == 0.5
    np.testing.assert_allclose(s.targets[4], [1.0, 0.0], atol=1e-12)
    assert ("herder", 1) in s.became_fresh and s.became_stale == []


def test_stale_herder_inactive_and_stale_target_keeps_its_position(params):
    t = tracker(params, stale_s=0.3)
    for j in range(5):
        t.on_pose("target", j, pose(0, 1.5 + 0.0275 * j), 0)
    for i in range(3):
        t.on_pose("herder", i, pose(0), 0)
    assert t.snapshot(300 * MS).herder_active.all()  # exactly stale_after_s old: still fresh
    t.on_pose("herder", 0, pose(250), 260 * MS)
    t.on_pose("target", 0, pose(250, 1.6), 260 * MS)
    s = t.snapshot(301 * MS)
    assert s.herder_active.tolist() == [True, False, False]
    assert sorted(s.became_stale) == [
        ("herder", 1),
        ("herder", 2),
        ("target", 1),
        ("target", 2),
        ("target", 3),
        ("target", 4),
    ]
    np.testing.assert_allclose(s.targets[:, 0], [0.1 / 0.0275, 1, 2, 3, 4], atol=1e-9)  # stale ones: last known
    assert t.snapshot(400 * MS).became_stale == []  # counted once per stale period
    t.on_pose("herder", 2, pose(390), 395 * MS)
    s = t.snapshot(400 * MS)
    assert s.herder_active.tolist() == [True, False, True] and s.became_fresh == [("herder", 2)]
    assert t.agents["herder"].stale_events.tolist() == [0, 1, 1]


def test_wrong_frame_rejected_and_logged_once_reordered_ignored(params):
    t = tracker(params)
    first = t.on_pose("herder", 2, pose(10, frame="odom"), 10 * MS)
    assert first is not None and "herder 2: pose in frame 'odom', expected 'mocap'" in first
    assert t.on_pose("herder", 2, pose(11, frame="odom"), 11 * MS) is None
    assert t.agents["herder"].rejected_frame.tolist() == [0, 0, 2] and not t.agents["herder"].seen[2]
    t.on_pose("herder", 0, pose(20, x=2.0), 21 * MS)
    t.on_pose("herder", 0, pose(15, x=9.0), 22 * MS)  # older than the one held: ignored
    assert t.agents["herder"].out_of_order.tolist() == [1, 0, 0]
    assert t.agents["herder"].position[0, 0] == pytest.approx(0.5 / 0.0275)
    assert t.age_ms()["samples"] == 1 and t.age_ms()["p50"] == pytest.approx(1.0)


def test_unstamped_poses_age_from_their_arrival(params):
    t = tracker(params, stale_s=0.1)
    t.on_pose("herder", 0, pose(0), 500 * MS)  # stamp 0: a driver that does not stamp
    assert t.fresh("herder", 600 * MS)[0] and not t.fresh("herder", 601 * MS)[0]


def test_non_finite_poses_rejected_and_logged_once(params):
    t = tracker(params)
    first = t.on_pose("target", 3, pose(5, x=math.nan), 5 * MS)
    assert first is not None and "target 3: non-finite pose" in first
    assert t.on_pose("target", 3, pose(6, yaw=math.inf), 6 * MS) is None
    assert t.agents["target"].rejected_nonfinite.tolist() == [0, 0, 0, 2, 0] and not t.agents["target"].seen[3]
    assert t.agents["target"].counts()["rejected_nonfinite"]["3"] == 2


def test_publish_pacer_keeps_the_rate_and_counts_missed_periods():
    pacer = pose_tracking.PublishPacer(0.01)
    assert pacer.due(100.0) and not pacer.due(100.005)  # the first call publishes; the next is due at 100.01
    assert pacer.due(100.008)  # a quarter period early is on time (timer jitter)
    assert not pacer.due(100.0149) and pacer.due(100.02)
    assert pacer.due(100.065) and pacer.missed == 3  # 100.03, .04, .05 passed without a call
    assert not pacer.due(100.066) and pacer.due(100.07) and pacer.ticks == 5


def test_body_radii_in_metres_must_match_the_params_times_the_scale(params):
    """The layout's herder_radius / target_radius (m) are shepherd.yaml's (a.u.) times the scale; a
    mismatch is one line naming the key and the a.u. value to set."""
    points, params = params, params.replace(herder_radius=0.3, target_radius=0.3)
    raw = {
        "frame": "mocap",
        "scale": 0.3,
        "goal": {"x": 0.0, "y": 0.0},
        "obstacles": [],
        "herders": [0],
        "targets": [0],
    }
    layout = lab_layout.parse_lab_layout({**raw, "herder_radius": 0.09, "target_radius": 0.0901}, params)
    assert layout.scale == 0.3
    with pytest.raises(lab_layout.LabLayoutError, match="herder_radius") as exc:
        lab_layout.parse_lab_layout({**raw, "herder_radius": 0.105}, params)
    assert "\n" not in str(exc.value) and "0.35 a.u." in str(exc.value)
    with pytest.raises(lab_layout.LabLayoutError, match="target_radius"):
        lab_layout.parse_lab_layout({**raw, "target_radius": 0.05}, points)
