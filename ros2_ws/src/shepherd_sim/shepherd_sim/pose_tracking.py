"""The pose bridge's memory of every agent: last pose (a.u.), its stamp, staleness; ROS-free.

The bridge feeds :class:`PoseTracker` each pose as it arrives (:meth:`PoseTracker.on_pose`) and asks
it for a snapshot at each published state (:meth:`PoseTracker.snapshot`), with times as integer
nanoseconds of the ROS clock. A pose's age is ``now - header.stamp`` (the arrival time where a
driver leaves the stamp at zero, or with ``stamp_source: arrival``): this assumes that the stamp is
the capture time and that the clocks of the mocap host and the bridge agree (chrony, PTP) to better
than ``stale_after_s``. :class:`ClockSkew` checks it: arrival - stamp, the median over the newest
poses, below ``-max_clock_skew_s`` (stamps in the future) or above ``stale_after_s`` (every pose
older than the stale limit on arrival: unsynced clocks, or a driver that stamps late) gives one
warning naming the offset. A stamp in the future counts as its arrival time, so a pose never stays
fresh longer than ``stale_after_s`` after it arrived.

Rules:
- a pose in another frame than the layout's, or with a NaN / infinite position or heading (a
  driver that lost the rigid body), is rejected (counted per agent; the caller logs the first one
  of each agent);
- a pose older than the newest one already held for that agent (reordered by the network) is
  ignored and counted;
- an agent whose newest pose is older than ``stale_after_s`` (or that was never seen) is stale:
  a stale herder is inactive (``herder_active`` false) at its last position and heading (never
  seen: (0, 0), yaw 0); a stale target keeps its last known position and heading, still counts in
  chi and is ``target_active`` false (its driver commands it zero);
- states are published only once every target has been seen (:meth:`PoseTracker.missing_targets`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from shepherd_sim.lab_layout import LabLayout
from shepherd_sim.pose_messages import PlanarPose

KINDS = ("herder", "target")
SKEW_WINDOW = 200  # arrival - stamp offsets in the clock-skew median, the newest ones
SKEW_MIN_SAMPLES = 20  # offsets before the first clock-skew verdict
AGE_SAMPLES = 1 << 16  # pose ages (at arrival) kept for the percentiles, the newest ones
COUNTS = ("received", "rejected_frame", "rejected_nonfinite", "out_of_order", "stale_events")  # per agent


@dataclass
class AgentPoses:
    """The newest accepted pose of each of K agents of one kind.

    ids: (K,) agent ids; position: (K, 2) a.u.; yaw: (K,) rad; stamp_ns: (K,) int (-1: never seen);
    received, rejected_frame, rejected_nonfinite, out_of_order, stale_events: (K,) counts; stale: (K,) bool, as of the
    last snapshot.
    """

    ids: np.ndarray
    position: np.ndarray = field(init=False)
    yaw: np.ndarray = field(init=False)
    stamp_ns: np.ndarray = field(init=False)
    received: np.ndarray = field(init=False)
    rejected_frame: np.ndarray = field(init=False)
    rejected_nonfinite: np.ndarray = field(init=False)
    out_of_order: np.ndarray = field(init=False)
    stale_events: np.ndarray = field(init=False)
    stale: np.ndarray = field(init=False)

    def __post_init__(self) -> None:
        k = len(self.ids)
        self.position = np.zeros((k, 2))
        self.yaw = np.zeros(k)
        self.stamp_ns = np.full(k, -1, dtype=np.int64)
        for name in COUNTS:
            setattr(self, name, np.zeros(k, dtype=np.int64))
        self.stale = np.ones(k, dtype=bool)

    @property
    def seen(self) -> np.ndarray:
        """(K,) bool: a pose was accepted at least once."""
        return self.stamp_ns >= 0

    def counts(self) -> dict:
        """Per-agent counts keyed by id (JSON-ready)."""
        ids = [str(int(i)) for i in self.ids]
        return {name: dict(zip(ids, getattr(self, name).tolist())) for name in COUNTS}


@dataclass(frozen=True)
class Snapshot:
    """What one SwarmState carries: herders (N, 2) a.u., herder_yaw (N,) rad, herder_active (N,) bool,
    targets (M, 2) a.u.; became_stale / became_fresh: (kind, id) pairs that changed since the last one;
    target_yaw (M,) rad and target_active (M,) bool (false: the target's pose is stale)."""

    herders: np.ndarray
    herder_yaw: np.ndarray
    herder_active: np.ndarray
    targets: np.ndarray
    became_stale: list[tuple[str, int]]
    became_fresh: list[tuple[str, int]]
    target_yaw: np.ndarray
    target_active: np.ndarray


class ClockSkew:
    """The offset arrival - header.stamp of the newest poses (ns) and the one warning when it shows that
    the stamps cannot be judged against this clock: median below ``-max_skew_s`` or above ``stale_after_s``."""

    def __init__(self, stale_after_s: float, max_skew_s: float, window: int = SKEW_WINDOW) -> None:
        self.stale_after_ns, self.max_skew_ns = round(stale_after_s * 1e9), round(max_skew_s * 1e9)
        self.offsets = np.zeros(window, dtype=np.int64)
        self.count = 0
        self.warned = False

    def median_ns(self) -> int | None:
        """Median offset over the window (None before any pose)."""
        if not self.count:
            return None
        return int(np.median(self.offsets[: min(self.count, len(self.offsets))]))

    def add(self, offset_ns: int) -> str | None:
        """One pose's arrival - stamp; the warning, once, when the median is out of bounds."""
        self.offsets[self.count % len(self.offsets)] = offset_ns
        self.count += 1
        if self.warned or self.count < SKEW_MIN_SAMPLES or self.count % SKEW_MIN_SAMPLES:
            return None
        median = self.median_ns()
        if -self.max_skew_ns <= median <= self.stale_after_ns:
            return None
        self.warned = True
        n = min(self.count, len(self.offsets))
        why = (
            f"stamped {-median * 1e-9:.3f} s in the future (beyond max_clock_skew_s {self.max_skew_ns * 1e-9:g} s): "
            "they count as their arrival time"
            if median < 0
            else f"older than stale_after_s {self.stale_after_ns * 1e-9:g} s on arrival: their agents are stale"
        )
        return (
            f"clock skew: poses arrive {median * 1e-9:+.3f} s after their header stamps (arrival - stamp, median "
            f"of {n} poses), {why}; sync the mocap host's clock with this one (chrony, PTP) or run with "
            "stamp_source:=arrival"
        )


class PoseTracker:
    """Last poses of the layout's herders and targets, with the staleness rule of ``stale_after_s``;
    ``stamp_source`` 'header' (a pose's time is its header stamp) or 'arrival' (its arrival time)."""

    def __init__(
        self, layout: LabLayout, stale_after_s: float, stamp_source: str = "header", max_clock_skew_s: float = 0.05
    ) -> None:
        self.layout = layout
        self.stale_after_ns = round(stale_after_s * 1e9)
        self.use_header = stamp_source == "header"
        self.skew = ClockSkew(stale_after_s, max_clock_skew_s)
        self.agents = {"herder": AgentPoses(layout.herder_ids), "target": AgentPoses(layout.target_ids)}
        self.ages_ns = np.zeros(AGE_SAMPLES, dtype=np.int64)
        self.age_count = 0

    def on_pose(self, kind: str, index: int, pose: PlanarPose, now_ns: int) -> str | None:
        """Take agent ``index`` (its row in the layout's ids) of ``kind``'s pose, arrived at ``now_ns``.

        Returns None if it was accepted or ignored as reordered, the reason it was rejected (a wrong
        frame, a non-finite pose) on that agent's first rejection of that kind, for a log-once warning,
        or the clock-skew warning (once).
        """
        a = self.agents[kind]
        if pose.frame_id != self.layout.frame:
            a.rejected_frame[index] += 1
            if a.rejected_frame[index] == 1:
                return (
                    f"{kind} {a.ids[index]}: pose in frame '{pose.frame_id}', expected '{self.layout.frame}': rejected "
                    "(counted; logged once per agent)"
                )
            return None
        if not (math.isfinite(pose.x) and math.isfinite(pose.y) and math.isfinite(pose.yaw)):
            a.rejected_nonfinite[index] += 1
            if a.rejected_nonfinite[index] == 1:
                return f"{kind} {a.ids[index]}: non-finite pose {pose[2:]} rejected (counted; logged once per agent)"
            return None
        warning = None
        stamp = now_ns
        if self.use_header and pose.stamp_ns > 0:
            warning = self.skew.add(now_ns - pose.stamp_ns)
            stamp = min(pose.stamp_ns, now_ns)
        if stamp < a.stamp_ns[index]:
            a.out_of_order[index] += 1
            return warning
        a.position[index] = self.layout.to_au_xy(pose.x, pose.y)
        a.yaw[index] = pose.yaw
        a.stamp_ns[index] = stamp
        a.received[index] += 1
        self.ages_ns[self.age_count % AGE_SAMPLES] = now_ns - stamp
        self.age_count += 1
        return warning

    def missing_targets(self) -> np.ndarray:
        """Ids of the targets never seen (the bridge publishes nothing until this is empty)."""
        t = self.agents["target"]
        return t.ids[~t.seen]

    def fresh(self, kind: str, now_ns: int) -> np.ndarray:
        """(K,) bool: seen, and the newest pose is at most ``stale_after_s`` old at ``now_ns``."""
        a = self.agents[kind]
        return a.seen & (now_ns - a.stamp_ns <= self.stale_after_ns)

    def snapshot(self, now_ns: int) -> Snapshot:
        """The state at ``now_ns``; updates the stale flags and counts the agents that just went stale."""
        changed: dict[str, list[tuple[str, int]]] = {"stale": [], "fresh": []}
        for kind, a in self.agents.items():
            stale = ~self.fresh(kind, now_ns)
            went_stale, went_fresh = stale & ~a.stale, ~stale & a.stale
            a.stale_events += went_stale
            changed["stale"] += [(kind, int(i)) for i in a.ids[went_stale]]
            changed["fresh"] += [(kind, int(i)) for i in a.ids[went_fresh]]
            a.stale = stale
        h, t = self.agents["herder"], self.agents["target"]
        return Snapshot(
            h.position.copy(),
            h.yaw.copy(),
            ~h.stale,
            t.position.copy(),
            changed["stale"],
            changed["fresh"],
            t.yaw.copy(),
            ~t.stale,
        )

    def age_ms(self) -> dict:
        """Percentiles of the pose ages at arrival (now - stamp: latency, ms) over the newest poses."""
        ages = self.ages_ns[: min(self.age_count, AGE_SAMPLES)] * 1e-6
        if not ages.size:
            return {"p50": None, "p99": None, "max": None, "samples": 0}
        return {
            "p50": float(np.percentile(ages, 50)),
            "p99": float(np.percentile(ages, 99)),
            "max": float(ages.max()),
            "samples": int(self.age_count),
        }


class PublishPacer:
    """When the bridge publishes its next state: every ``period_s`` s of the steady clock.

    Asked by the bridge's timer and by every arriving pose: rclpy's EventsExecutor runs a backlog of
    subscription events before a timer's, so under a flood of poses (100 agents at 100 Hz) the timer
    alone would fall far behind. A call up to a quarter period early counts as on time (timer jitter);
    periods that passed without a call are skipped and counted in ``missed``.
    """

    def __init__(self, period_s: float) -> None:
        self.period_s = period_s
        self.next_s: float | None = None  # steady time the next state is due
        self.ticks = 0
        self.missed = 0

    def due(self, now_s: float) -> bool:
        """True (and the schedule advances) if a state is due at ``now_s``."""
        if self.next_s is None:
            self.next_s = now_s
        if now_s < self.next_s - 0.25 * self.period_s:
            return False
        late = max(0, int((now_s - self.next_s) // self.period_s))
        self.missed += late
        self.next_s += (late + 1) * self.period_s
        self.ticks += 1
        return True
