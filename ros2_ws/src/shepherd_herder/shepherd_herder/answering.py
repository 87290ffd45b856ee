"""A herder process's answering loop, ROS-thin: one state subscription, one parse, one decision for all its herders.

:class:`Herders` answers every SwarmState with the commands of the herder ids it runs. Whether a
process runs one herder (``ros2 run shepherd_herder herder``, a robot) or fifty
(``python -m shepherd_herder.herders``), it reads the state once, computes every herder's command
with :func:`shepherd_core.selection.group_commands` (each exactly what that herder alone would
send: decentralized, no messages between herders) and sends them either

- each on its herder's ``cmd_vel`` (geometry_msgs/TwistStamped; the robot-facing form), or
- all in one shepherd_msgs/HerderCommands on ``/swarm/commands`` (``group_commands``: one
  publish per state instead of K, for simulated fleets).

It announces the ids it runs once on the latched ``/swarm/herder_groups`` (shepherd_msgs/HerderGroup),
so the world knows that one state reader serves them.

Unicycle herders (``Params.herder_model: unicycle``): the policy and the selection see the
positions :func:`shepherd_core.unicycle.observed_positions` gives (from the state's herder_yaw),
and the holonomic command is turned into (v, omega) by :func:`shepherd_core.unicycle.track`,
sent as linear.x = v, angular.z = omega (the diff_drive_controller convention). Time scale k
(``Params.time_scale``, :mod:`shepherd_core.time_scale`): the core decides in the policy's time and
every command goes out per lab second, linear and angular divided by k (the world multiplies them
back); the state's t (lab seconds) is divided by k before the idle rules see it. Robots get safety
stops: the collision guard of the herding file (:func:`shepherd_core.guard.guard_group`, the
evaluator's :func:`shepherd_core.guard.guard_commands`) acts on the holonomic command before the
tracking; a herder that the state marks inactive (the world's, or the pose bridge's stale pose) and
every herder while the e-stop holds answers with zero; while the newest state is older than
``state_timeout_s`` every herder gets zero commands at 10 Hz (:mod:`shepherd_sim.safety`: the
latch of ``/swarm/estop``, ``require_estop``, the first states held until the latched sample came,
and the watchdog; a watchdog zero is stamped with the system clock, a time no state carries).
Message fields to and from arrays: :mod:`shepherd_sim.conversions`.

An idle rule with memory (``search``: each herder's coverage map) keeps it here, one row per
herder of the state, written only from this process's own herders' positions: a new episode (a
state at step 0, or a step count that went back) or a changed herder count starts an empty one,
and so does a restarted process (it has seen nothing yet; the evaluator's record then no longer
applies to that episode).
"""

from __future__ import annotations

import time

import numpy as np
from geometry_msgs.msg import Twist, TwistStamped
from shepherd_msgs.msg import HerderCommands, HerderGroup, ObstacleSet, SwarmState

from shepherd_core import registry
from shepherd_core.geometry import Obstacles
from shepherd_core.guard import guard_group
from shepherd_core.params import HerdingConfig, TrackingConfig, load_tracking
from shepherd_core.selection import group_commands
from shepherd_core.time_scale import policy_time, to_lab_speed
from shepherd_core.unicycle import driving_headings, observed_positions, reversing_points, track
from shepherd_sim import conversions, topics
from shepherd_sim.command_link import CommandLink
from shepherd_sim.conversions import obstacle_mismatch
from shepherd_sim.ros_common import steady_clock
from shepherd_sim.safety import Safety, SafetyConfig


class WorldWatch:
    """Logs when the world goes silent (no state for ``timeout_s`` s of wall time) and when a
    world appears again or a new one starts (state stamps restart: they only grow within a run)."""

    def __init__(self, log, timeout_s: float) -> None:
        self.log, self.timeout_s = log, timeout_s
        self.last_wall: float | None = None  # monotonic s of the last state
        self.last_stamp_ns = -1
        self.silent = False
        self.worlds = 0  # worlds seen so far

    def on_state(self, stamp_ns: int, now: float) -> None:
        """A state with ``stamp_ns`` arrived at ``now``."""
        if self.last_wall is None or stamp_ns < self.last_stamp_ns:
            self.worlds += 1
            if self.worlds > 1:
                self.log.warning(
                    f"a new world: state stamps restarted at t = {stamp_ns * 1e-9:.3f} s (world "
                    f"#{self.worlds} seen by this herder)"
                )
        elif self.silent:
            self.log.info(f"the world is back after {now - self.last_wall:.1f} s of silence")
        self.silent = False
        self.last_wall, self.last_stamp_ns = now, stamp_ns

    def check(self, now: float) -> None:
        """Periodic check: warn once per silence."""
        if self.last_wall is not None and not self.silent and now - self.last_wall > self.timeout_s:
            self.silent = True
            self.log.warning(
                f"the world went silent: no state for {now - self.last_wall:.1f} s (waiting for it or a new one)"
            )


class Herders:
    """Answers each SwarmState with the commands of herders ``ids`` (K,), computed in one call.

    ``cmd_topics``: one TwistStamped topic per herder (relative names resolve in ``node``'s
    namespace), or None to send every answer in one HerderCommands on /swarm/commands;
    ``stamped`` False sends plain Twist on those topics (for a robot base; the world reads
    TwistStamped). ``tracking``: the unicycle tracking law (None: the packaged unicycle.yaml).
    ``metres_per_au`` > 0: linear velocities go out in m/s (a.u. per lab second times it), for robots;
    0: a.u. per lab second, the simulated world's unit. Angular rates are rad per lab second either
    way. Lab second: the policy's second times ``params.time_scale``. ``safety``: the e-stop and
    watchdog settings (None: the defaults, :class:`shepherd_sim.safety.SafetyConfig`).
    """

    def __init__(
        self,
        node,
        ids: list[int],
        controller,
        params,
        sensing_radius: float | None,
        herding: HerdingConfig,
        world_timeout_s: float = 3.0,
        cmd_topics: list[str] | None = None,
        stamped: bool = True,
        tracking: TrackingConfig | None = None,
        metres_per_au: float = 0.0,
        safety: SafetyConfig | None = None,
    ) -> None:
        self.node, self.ids, self.controller, self.params = node, np.asarray(ids, dtype=np.int64), controller, params
        self.sensing_radius, self.herding, self.stamped = sensing_radius, herding, stamped
        self.linear_scale = metres_per_au if metres_per_au > 0 else 1.0
        self.tracking = tracking if tracking is not None or not params.unicycle else load_tracking()
        self.log = node.get_logger()
        self.error: str | None = None  # set on a fatal inconsistency (the process exits 2)
        self.watch = WorldWatch(self.log, world_timeout_s)
        node.create_timer(
            min(1.0, world_timeout_s / 2), lambda: self.watch.check(time.monotonic()), clock=steady_clock()
        )
        self.obstacles = None
        self.obstacles_ns = None
        self.pending = None  # a state held: it came before its episode's obstacles or the e-stop's sample
        self.warned_missing: set[int] = set()
        self.memory = None  # the idle rule's per-herder state (registry.idle_memory), per episode
        self.direction = np.ones(0)  # each unicycle's driving direction (+1 / -1), per episode
        self.memory_step = -1  # the step of the last state it recorded
        # state QoS (realtime: freshest only) and test-only command faults
        self.link = CommandLink(node, int(self.ids[0]))
        self.error = self.error or self.link.error
        stream = topics.stream_qos()
        if cmd_topics is None:
            self.group_pub = node.create_publisher(HerderCommands, topics.COMMANDS, stream)
            self.cmd_pubs = []
        else:
            self.group_pub = None
            self.cmd_pubs = [node.create_publisher(TwistStamped if stamped else Twist, n, stream) for n in cmd_topics]
        self._announce(cmd_topics is None)
        self.safety = Safety(node, safety or SafetyConfig(), self.publish_zero, self._answer_held)
        node.create_subscription(ObstacleSet, topics.OBSTACLES, self.on_obstacles, topics.latched_qos())
        # raw: the state arrives as CDR bytes and is read straight into arrays (conversions.swarm_arrays_cdr)
        node.create_subscription(SwarmState, topics.STATE, self.on_state, self.link.state_qos, raw=True)

    def _announce(self, group_commands: bool) -> None:
        self.roster_pub = self.node.create_publisher(HerderGroup, topics.HERDER_GROUPS, topics.roster_qos())
        msg = HerderGroup(
            name=self.node.get_fully_qualified_name(),
            herder_ids=self.ids.tolist(),
            group_commands=group_commands,
        )
        msg.header.stamp, msg.header.frame_id = self.node.get_clock().now().to_msg(), conversions.FRAME
        self.roster_pub.publish(msg)

    @property
    def estop(self) -> bool:
        """True while the e-stop zeroes every command."""
        return self.safety.stopped

    def on_estop(self, msg) -> None:
        """A /swarm/estop sample (std_msgs/Bool), as the latch's subscription delivers it."""
        self.safety.on_estop(msg)

    def _answer_held(self) -> None:
        """The e-stop's latched sample came (or did not in time): answer the state held meanwhile."""
        if self.pending is not None:
            state, self.pending = self.pending, None
            self.on_state(state)

    def publish_zero(self) -> None:
        """One zero command for every herder of this process, stamped with the system clock (the watchdog's)."""
        ns, k = time.time_ns(), len(self.ids)
        if self.group_pub is not None:
            data = conversions.herder_commands_cdr(ns, self.ids, np.zeros((k, 2)), np.zeros(k))
            self.link.publish(self.group_pub, data)
            return
        zero = np.zeros(2)
        for pub in self.cmd_pubs:
            self.link.publish(pub, conversions.command_cdr(ns, zero) if self.stamped else conversions.twist_cdr(zero))

    def on_obstacles(self, msg: ObstacleSet) -> None:
        mismatch = obstacle_mismatch(msg, self.params)
        if mismatch is not None:
            self.error = mismatch
            return
        centers, yaw = conversions.obstacle_arrays(msg)
        self.obstacles = Obstacles(centers[None], yaw[None])
        self.obstacles_ns = conversions.stamp_to_ns(msg.header.stamp)
        if self.pending is not None:
            state, self.pending = self.pending, None
            self.on_state(state)

    def _rows(self, state_ids: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(rows in the state of this process's herders that it has, their positions in ``ids``); warns
        once per id the state lacks."""
        match = self.ids[:, None] == state_ids[None, :]  # (K, N)
        present = match.any(axis=1)
        for i in self.ids[~present]:
            if int(i) not in self.warned_missing:
                span = f"ids {state_ids.min()}..{state_ids.max()}" if len(state_ids) else "no herders"
                self.log.warning(f"herder id {i} is not in the world's state ({span}): not answering")
                self.warned_missing.add(int(i))
        return match.argmax(axis=1)[present], np.flatnonzero(present)

    def on_state(self, data: bytes) -> None:
        """One serialized SwarmState: answer it with every herder's command (serialized too)."""
        if self.error is not None:
            return
        self.safety.on_state()
        if self.safety.settling():  # a stop may be latched: its sample first
            self.pending = data
            return
        state = conversions.swarm_arrays_cdr(data)
        self.watch.on_state(state.stamp_ns, time.monotonic())
        # Step 0 opens an episode: its obstacles carry the same stamp (they may arrive second).
        if self.obstacles is None or (state.step == 0 and self.obstacles_ns != state.stamp_ns):
            self.pending = data
            return
        rows, mine = self._rows(state.herder_ids)
        if rows.size == 0:
            return
        linear, angular = self.decide(state, rows)
        k = self.params.time_scale
        linear, angular = to_lab_speed(linear, k) * self.linear_scale, to_lab_speed(angular, k)
        if self.group_pub is not None:
            data = conversions.herder_commands_cdr(state.stamp_ns, self.ids[mine], linear, angular)
            self.link.publish(self.group_pub, data)
            return
        for k, command, turn in zip(mine, linear, angular):
            data = (
                conversions.command_cdr(state.stamp_ns, command, angular_z=turn)
                if self.stamped
                else conversions.twist_cdr(command, turn)
            )
            self.link.publish(self.cmd_pubs[k], data)

    def decide(self, state: conversions.SwarmArrays, rows: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The commands of the herders at ``rows`` (K,) of ``state``, in the policy's time: linear (K, 2)
        (holonomic: the velocity a.u./s; unicycle: (v a.u./s, 0)) and angular (K,) (holonomic: 0;
        unicycle: omega rad/s, within ``params.policy_omega_max``)."""
        herders, own, heading = state.herders[None], None, None
        axles, yaw = herders, np.zeros(herders.shape[:2])
        # Herders the world marks inactive (silent, dead) are no competitors: the same rule as the evaluator's.
        memory, direction = self._episode_state(state.step, len(state.herder_ids))
        if self.params.unicycle:
            yaw = state.yaw()[None]
            own = reversing_points(herders, yaw, self.tracking, direction[None])
            heading = driving_headings(yaw, direction[None])
            herders = observed_positions(herders, yaw, self.tracking)
        u = group_commands(
            rows,
            self.controller,
            herders,
            state.targets[None],
            self.obstacles,
            self.params,
            self.sensing_radius,
            state.herder_active[None],
            self.herding,
            policy_time(state.t, self.params.time_scale),
            memory,
            own,
            heading,
        )
        # the collision guard (herding.yaml's collision_guard): the evaluator's call, on this process's rows
        u = guard_group(
            rows,
            u,
            axles,
            yaw,
            state.targets[None],
            self.params,
            self.herding,
            self.sensing_radius,
            state.herder_active[None],
            self.tracking,
            direction[None],
            self.obstacles,
        )
        angular = np.zeros(len(rows))
        if self.params.unicycle:
            mine = direction[rows]  # a copy: track updates it, then it is stored back
            vw = track(u, yaw[0, rows], self.tracking, self.params.unicycle_v_max, self.params.policy_omega_max, mine)
            direction[rows] = mine
            u = np.zeros_like(u)
            u[:, 0], angular = vw[:, 0], vw[:, 1]
        stop = ~state.herder_active[rows] | self.estop  # a robot the state calls inactive (stale) stands still
        u[stop], angular[stop] = 0.0, 0.0
        return u, angular

    def _episode_state(self, step: int, num_herders: int):
        """The idle rule's memory (1, N) and the unicycles' driving directions (N,) for a state at
        ``step`` with ``num_herders`` herders: kept across the steps of an episode, new at step 0,
        when the step went back or N changed."""
        if step == 0 or step < self.memory_step or self.direction.shape != (num_herders,):
            self.memory = registry.idle_memory(self.herding, (1, num_herders), self.params, self.sensing_radius)
            self.direction = np.ones(num_herders)
        self.memory_step = step
        return self.memory, self.direction
