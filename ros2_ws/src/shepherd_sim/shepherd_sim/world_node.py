"""`ros2 run shepherd_sim world`: the shepherding world, integrating the core's dynamics over ROS 2.

One seeded episode at a time runs on :class:`shepherd_core.sim.BatchSim` with B = 1 and
seed ``seed + e`` for episode ``e``, exactly as the batch evaluator samples it. Every step it
publishes one SwarmState snapshot and /clock; every ``status_every`` steps an EpisodeStatus
(and one with done=true at the episode's end); every ``view_every`` steps PoseArray and
MarkerArray views; at each episode start the latched ObstacleSet.

Modes (the rules are :mod:`shepherd_sim.scheduling`, ROS-free and unit-tested):
- ``lockstep``: state k is published, step k+1 is taken once every active herder has answered
  with a command stamped like state k (commands indexed by herder id, so the DDS arrival order
  does not matter). Deterministic, as fast as the machine allows.
- ``realtime``: a steady timer at 1/dt integrates with each herder's last command; a command
  older than ``max_command_age_s`` counts as zero. Missed periods, stale commands and unanswered
  states are counted. Commands are read with :func:`shepherd_sim.topics.fresh_qos` (best effort,
  keep last 1: the newest command matters, not every one); herders started with ``realtime:=true``
  read the states the same way.

Commands arrive on each herder's ``/herder_<id>/cmd_vel`` (TwistStamped: one herder per process,
a robot) and on ``/swarm/commands`` (HerderCommands: all the answers of a process that runs many
herders, one message per state; :mod:`shepherd_herder.herders`), read raw and alike. Herder
processes announce their ids on the latched ``/swarm/herder_groups``: a herder is discovered when
its cmd_vel has a publisher or an announcing process answers for it on /swarm/commands, and the
world starts once the state reaches one reader per process (plus ``extra_state_subscribers``).

Herders: a herder silent for ``herder_timeout_s`` while the world waits (or not discovered
within ``startup_timeout_s``) is inactive (zero command, herder_active false); it is active
again once it answers. Herders never discovered are named in the log and in every metrics
record (``never_joined``). Identity: every 0.5 s each herder id must have one source: two
answers to one state for one id, or one id announced by two processes (two herders with the same
id) is logged and counted (``duplicate_ids``: id -> sources); in lockstep it stops the run (record
with ``aborted``, exit 1). Commands with NaN/inf are rejected (zero), out-of-range ones are
clamped to v_H per axis (unicycles: |v| to v_max, |omega| to omega_max; all per lab second, see
the time scale below); both are counted and logged once per herder.

Global time: header.stamp of state k of episode e is (sum over earlier episodes of their
published states, steps + 1 each, plus k) * k_s dt, equal to the /clock time; strictly increasing,
so no command for one episode's last state can be taken for the next episode's first. The
world's own timers use the steady wall clock (use_sim_time does not affect them).

Time scale k_s (``time_scale``, :mod:`shepherd_core.time_scale`): the core steps dt in the policy's
time; the world is the lab, k_s times slower. Its realtime period is k_s dt of wall time, stamps and
/clock advance k_s dt per step, and the times it reports (SwarmState.t, EpisodeStatus t and
gathering_time, the record's gathering_time and hold_s) are lab seconds; step counts are the
core's. Commands arrive per lab second (a.u./s, rad/s): they are checked against the limits in
those units (the policy's / k_s) and multiplied by k_s before the core steps. The record carries
``time_scale``; its ``dt`` is the policy's step. ``hold_s`` is read in the policy's seconds (as
the evaluator's --hold-s), the run knobs ending in _s are wall seconds.

Every parameter of shepherd.yaml is a ROS parameter (defaults from ``params_file`` or the
packaged file), validated by Params.replace; N, M, C, seed and episodes by the core's
``scenario.check_scenario_args``. All parameters are read-only: they are read once at start, so
``ros2 param set`` is refused. Bad input: one line on stderr, exit code 2.
Exit 0 when all episodes are done, 1 when the run failed, with one line saying why: a duplicate
herder id in lockstep (the episode's record says ``aborted``), or herders that never joined (after
the episodes, which run without them; every record names them in ``never_joined``); 130 when
interrupted.
"""

from __future__ import annotations

import json
import sys
import time

import numpy as np

import rclpy
from geometry_msgs.msg import PoseArray, TwistStamped
from rclpy.executors import ExternalShutdownException
from shepherd_msgs.msg import EpisodeStatus, HerderCommands, HerderGroup, ObstacleSet, SwarmState
from rosgraph_msgs.msg import Clock
from visualization_msgs.msg import MarkerArray

from shepherd_core.hold import hold_steps_of
from shepherd_core.params import Params, ParamsError
from shepherd_core.scenario import ScenarioError
from shepherd_core.sim import BatchSim
from shepherd_core.time_scale import lab_record, lab_step_ns, lab_time, to_lab_speed, to_policy_speed
from shepherd_sim import conversions, topics, views
from shepherd_sim.ros_common import (
    NodeConfigError,
    fail,
    first_line,
    make_executor,
    shutdown,
    spin_while,
    steady_clock,
    wait_for_all_acked,
)
from shepherd_sim.scheduling import Lockstep, make_schedule
from shepherd_sim.command_check import CommandCheck, percentile_ms
from shepherd_sim.world_config import RunConfig, declare_params

PROG = "world"
LINGER_S = 0.5  # keep spinning after the last episode so reliable readers get the final messages
ACK_TIMEOUT_S = 10.0  # at exit, wait this long at most for slow reliable readers to acknowledge everything
LATENCY_KEEP = 256  # published stamps remembered for state-to-command latency


class World:
    """The world node's state machine (wait for herders -> episodes -> done); stepping decided by
    a :mod:`shepherd_sim.scheduling` schedule."""

    def __init__(self, node, params: Params, cfg: RunConfig) -> None:
        self.node, self.params, self.cfg = node, params, cfg
        self.log = node.get_logger()
        self.k = params.time_scale  # lab time = k x the policy's
        self.dt_ns = lab_step_ns(params.dt, self.k)  # one step in lab ns (stamps, /clock)
        self.period_s = lab_time(params.dt, self.k)  # the realtime period, wall s
        n = cfg.num_herders
        limits = (params.unicycle_v_max, params.policy_omega_max) if params.unicycle else (params.herder_speed,) * 2
        self.check = CommandCheck(n, to_lab_speed(np.array(limits), self.k), self.log)  # per lab second
        timeouts = (cfg.herder_timeout_s, cfg.startup_timeout_s, cfg.max_command_age_s)
        self.schedule = make_schedule(cfg.mode, n, *timeouts, self.period_s, time.monotonic())
        self.episode = 0
        self.global_index = 0  # index of the current state in the run, its stamp is this * dt
        # per episode (reset by _begin_episode); here too, for commands that arrive before it (a
        # herder of an earlier world answering its old states during the startup wait)
        self.latencies: list[float] = []
        self.pub_times: dict[int, float] = {}
        self.finished = False
        self.failure: str | None = None  # why the run failed (the node exits 1), e.g. a duplicate herder id in lockstep
        self.never_joined: list[int] = []  # herders not discovered within startup_timeout_s
        self.duplicates: dict[int, int] = {}  # herder id -> most publishers seen on its cmd_vel topic (> 1)
        self.answered_twice: set[int] = set()  # herder ids with two commands for one state
        self.last_answer_ns = np.full(n, -1, dtype=np.int64)  # stamp of the state each herder answered last
        self.groups: dict[
            str, tuple[np.ndarray, bool]
        ] = {}  # announced herder processes: name -> (ids, group_commands)
        self.warned_ids: set[int] = set()  # out-of-range ids in commands or announcements, logged once
        self.sim = self._sample(0)  # infeasible layouts fail here, before any waiting

        stream, latched = topics.stream_qos(), topics.latched_qos()
        self.pub_state = node.create_publisher(SwarmState, topics.STATE, stream)
        self.pub_obstacles = node.create_publisher(ObstacleSet, topics.OBSTACLES, latched)
        self.pub_status = node.create_publisher(EpisodeStatus, topics.STATUS, stream)
        self.pub_herders = node.create_publisher(PoseArray, topics.HERDER_POSES, stream)
        self.pub_targets = node.create_publisher(PoseArray, topics.TARGET_POSES, stream)
        self.pub_markers = node.create_publisher(MarkerArray, topics.MARKERS, stream)
        self.pub_clock = node.create_publisher(Clock, topics.CLOCK, stream)
        # raw: commands arrive as CDR bytes, read with conversions.command_of_cdr (no message objects per command)
        self.subs = [
            node.create_subscription(
                TwistStamped,
                topics.herder_cmd_topic(i),
                self._command_callback(i),
                topics.reader_qos(cfg.mode),
                raw=True,
            )
            for i in range(n)
        ]
        # herder processes answering for many herders in one message, and their announcements
        self.sub_commands = node.create_subscription(
            HerderCommands, topics.COMMANDS, self._on_group_commands, topics.group_reader_qos(cfg.mode), raw=True
        )
        node.create_subscription(HerderGroup, topics.HERDER_GROUPS, self._on_group, topics.roster_qos())

        self.clock = steady_clock()
        self.wait_timer = node.create_timer(0.05, self._wait_for_herders, clock=self.clock)
        self.watch_timer = None
        self.tick_timer = None
        self.identity_timer = None
        self.log.info(
            f"{cfg.mode} world: {n} herders, {cfg.num_targets} targets, {cfg.num_obstacles} obstacles, "
            f"{cfg.episodes} episode(s) from seed {cfg.seed}, max {cfg.max_steps} steps, dt={params.dt}"
            f"{f', time scale {self.k:g} (lab step {self.period_s:g} s)' if self.k != 1 else ''}; "
            f"waiting up to {cfg.startup_timeout_s:g} s for the herders"
        )

    # --- episodes ------------------------------------------------------------------------------
    def _sample(self, episode: int) -> BatchSim:
        c = self.cfg
        return BatchSim.sample(
            self.params,
            c.num_herders,
            c.num_targets,
            c.num_obstacles,
            [c.seed + episode],
            max_steps=c.max_steps,
            hold_steps=hold_steps_of(c.hold_s, self.params.dt),
        )

    def _found_herders(self) -> tuple[np.ndarray, bool]:
        """(found (N,): herders whose answers can reach the world, True when every state reader is matched too).

        A herder is found when its cmd_vel topic has a publisher, or when a process that answers on
        /swarm/commands announced it and every such process's command writer is matched. The state
        must reach one reader per announced process, one per other found herder (a process
        that did not announce itself) and the extra readers (a recorder)."""
        n = self.cfg.num_herders
        found = np.array([s.get_publisher_count() > 0 for s in self.subs], dtype=bool)
        announced = np.zeros(n, dtype=bool)
        for ids, _ in self.groups.values():
            announced[ids] = True
        group_writers = sum(group for _, group in self.groups.values())
        if self.sub_commands.get_publisher_count() >= group_writers:
            for ids, group in self.groups.values():
                found[ids] |= group
        readers_needed = self.cfg.extra_state_subscribers + len(self.groups) + int((found & ~announced).sum())
        return found, self.pub_state.get_subscription_count() >= readers_needed

    def _wait_for_herders(self) -> None:
        found, readers_matched = self._found_herders()
        all_found = found.all() and readers_matched
        now = time.monotonic()
        if not self.schedule.startup_over(all_found, now):
            return
        self.wait_timer.cancel()
        self.node.destroy_timer(self.wait_timer)
        missing = self.schedule.start(found, now)
        if missing.size:
            self.never_joined = missing.tolist()
            self.log.error(
                f"herders never joined within {self.cfg.startup_timeout_s:g} s (inactive; the "
                f"run fails): {self.never_joined}"
            )
        self.identity_timer = self.node.create_timer(0.5, self._check_identities, clock=self.clock)
        if isinstance(self.schedule, Lockstep):
            self.watch_timer = self.node.create_timer(0.02, self._watch_lockstep, clock=self.clock)
        self._begin_episode()
        if not isinstance(self.schedule, Lockstep):
            self.tick_timer = self.node.create_timer(self.period_s, self._tick_realtime, clock=self.clock)

    def _begin_episode(self) -> None:
        if self.episode > 0:
            self.sim = self._sample(self.episode)
        self.ep_wall_start = time.monotonic()
        self.latencies: list[float] = []
        self.pub_times: dict[int, float] = {}
        self.schedule.new_episode()
        self.check.rejected[:] = 0
        self.check.clamped[:] = 0
        self.ep_start_index = self.global_index
        ns = self.global_index * self.dt_ns
        centers, yaw = self.sim.obstacles.centers[0], self.sim.obstacles.yaw[0]
        self.pub_obstacles.publish(conversions.obstacle_set_msg(ns, centers, yaw, self.params))
        self.static_markers = views.static_markers(centers, yaw, self.params, conversions.ns_to_stamp(ns))
        self._publish_state()

    def _episode_record(self) -> dict:
        """The metrics.jsonl record of the current episode (so far); times in lab seconds."""
        s = self.sim.summaries()[0]
        wall = time.monotonic() - self.ep_wall_start
        return {
            "episode": self.episode,
            **lab_record(s.as_dict(), self.k),
            "num_herders": self.cfg.num_herders,
            "num_targets": self.cfg.num_targets,
            "num_obstacles": self.cfg.num_obstacles,
            "mode": self.cfg.mode,
            "dt": self.params.dt,
            "time_scale": self.k,
            "wall_s": wall,
            "steps_per_s": s.steps / wall if wall > 0 else None,
            "realtime_factor": s.steps * self.period_s / wall if wall > 0 else None,
            "missed_periods": self.schedule.missed,
            "missed_fraction": self.schedule.missed_fraction(),
            "latency_ms_p50": percentile_ms(self.latencies, 50),
            "latency_ms_p99": percentile_ms(self.latencies, 99),
            "rejected_commands": self.check.rejected.tolist(),
            "clamped_commands": self.check.clamped.tolist(),
            "inactive_events": self.schedule.inactive_events,
            **self.schedule.counters(),  # realtime: stale_commands, late_commands, unanswered_states (per herder)
            "never_joined": self.never_joined,
            "duplicate_ids": {str(i): n for i, n in sorted(self.duplicates.items())},
        }

    def _write_record(self, record: dict) -> None:
        if self.cfg.metrics_path:
            with open(self.cfg.metrics_path, "a") as f:
                f.write(json.dumps(record) + "\n")  # NaN for t_g when not gathered, as in EpisodeSummary

    def _end_episode(self) -> None:
        s = self.sim.summaries()[0]
        self._publish_status(done=True)
        record = self._episode_record()
        tg = f"{record['gathering_time']:.2f} s ({s.gathering_step} steps)" if s.success else "not gathered"
        self.log.info(
            f"episode {self.episode} seed {s.seed}: chi={s.final_chi:.3f} t_g={tg} mean path "
            f"length={s.mean_path_length:.1f} a.u. "
            f"steps={s.steps} ({record['steps_per_s'] or 0:.0f} steps/s, "
            f"{record['realtime_factor'] or 0:.2f}x real time)"
            + (
                f"; hold {record['hold_s']:g} s: min chi {s.hold['hold_min_chi']:.3f}, chi >= 0.99 on "
                f"{100 * s.hold['hold_fraction_ge_0_99']:.1f}% of its steps, {s.hold['escaped']} escaped"
                if s.hold and s.hold["hold_steps"]
                else ""
            )
        )
        self._write_record(record)
        self.global_index += 1
        self.episode += 1
        if self.episode < self.cfg.episodes:
            self._begin_episode()
        else:
            self._finish()

    def _finish(self) -> None:
        self.finished = True
        for t in (self.watch_timer, self.tick_timer, self.identity_timer):
            if t is not None:
                t.cancel()

    def _check_identities(self) -> None:
        """Every herder id must have one live publisher on its cmd_vel topic: two answers to one state
        on one topic (two herders started with the same id) are reported, counted and, in lockstep,
        fail the run (the world could not tell whose command it steps with). The publisher count
        alone is no proof: a herder killed with SIGKILL stays in the DDS graph until its lease
        expires, and a herder restarted under its id meanwhile must be able to rejoin."""
        if self.finished:
            return
        announced = np.zeros(self.cfg.num_herders, dtype=np.int64)
        for ids, _ in self.groups.values():
            announced[ids] += 1
        for i in np.flatnonzero(announced > 1):
            if announced[i] > self.duplicates.get(int(i), 1):
                self.duplicates[int(i)] = int(announced[i])
                names = [name for name, (ids, _) in self.groups.items() if i in ids]
                self.log.error(f"duplicate herder id {i}: announced by {len(names)} herder processes {names}")
        for i in sorted(self.answered_twice):
            n = max(2, self.subs[i].get_publisher_count())
            if n > self.duplicates.get(i, 1):
                self.duplicates[i] = n
                self.log.error(f"duplicate herder id {i}: {n} publishers on {topics.herder_cmd_topic(i)}")
        if self.duplicates and isinstance(self.schedule, Lockstep):
            ids = sorted(self.duplicates)
            self.failure = f"duplicate herder ids {ids} in lockstep: the episode is not deterministic, stopping"
            self.log.error(self.failure)
            record = self._episode_record()
            record["aborted"] = self.failure
            self._write_record(record)
            self._finish()

    # --- publishing ----------------------------------------------------------------------------
    def _publish_state(self) -> None:
        ns = self.global_index * self.dt_ns
        k = self.global_index - self.ep_start_index
        h, t = self.sim.herders[0], self.sim.targets[0]
        state = conversions.SwarmArrays(
            stamp_ns=ns,
            episode=self.episode,
            step=k,
            t=lab_time(k * self.params.dt, self.k),
            herder_ids=np.arange(self.cfg.num_herders),
            herder_active=self.schedule.active,
            herders=h,
            targets=t,
            chi=float(self.sim.chi[0]),
            herder_yaw=self.sim.yaw[0],
            target_yaw=self.sim.target_robots.yaw[0] if self.sim.target_robots.enabled else None,
        )
        data = conversions.swarm_state_cdr(state)
        now = time.monotonic()
        self.schedule.published(ns, now)
        self.pub_times[ns] = now
        if len(self.pub_times) > LATENCY_KEEP:
            self.pub_times.pop(next(iter(self.pub_times)))
        self.pub_state.publish(data)
        self.pub_clock.publish(conversions.clock_cdr(ns))
        done = bool(self.sim.done[0])
        if k % self.cfg.status_every == 0 and not done:
            self._publish_status(done=False)
        if k % self.cfg.view_every == 0 or done:  # views are built only for topics someone reads
            if self.pub_herders.get_subscription_count():
                self.pub_herders.publish(conversions.pose_array_cdr(ns, h))
            if self.pub_targets.get_subscription_count():
                self.pub_targets.publish(conversions.pose_array_cdr(ns, t))
            if self.pub_markers.get_subscription_count():
                stamp = conversions.ns_to_stamp(ns)
                self.pub_markers.publish(views.marker_array(self.static_markers + views.agent_markers(h, t, stamp)))

    def _publish_status(self, done: bool) -> None:
        k = self.global_index - self.ep_start_index
        self.pub_status.publish(
            conversions.episode_status_msg(
                self.global_index * self.dt_ns,
                self.episode,
                self.cfg.seed + self.episode,
                k,
                self.params.dt,
                self.sim.metrics,
                0,
                done,
                time_scale=self.k,
            )
        )

    def wait_for_readers(self, timeout_s: float) -> None:
        """Block until every reliable reader acknowledged every message (or ``timeout_s``), so a slow
        reader (a recorder, a test) gets the last states before this process and its DDS queues exit."""
        pubs = (
            self.pub_state,
            self.pub_status,
            self.pub_clock,
            self.pub_herders,
            self.pub_targets,
            self.pub_markers,
            self.pub_obstacles,
        )
        unacked = wait_for_all_acked(pubs, timeout_s)
        if unacked is not None:
            self.log.warning(f"a reader of {unacked} did not acknowledge every message within {timeout_s:g} s")

    # --- stepping ------------------------------------------------------------------------------
    def _step(self, commands: np.ndarray) -> None:
        self.sim.step(commands[None])
        self.global_index += 1
        self._publish_state()
        if self.sim.done[0]:
            self._end_episode()

    def _command_callback(self, i: int):
        def callback(data: bytes) -> None:
            ns, linear, angular = conversions.twist_stamped_of_cdr(data)
            self._on_commands(np.array([i]), ns, linear.reshape(1, 2), np.array([angular]))

        return callback

    def _on_group_commands(self, data: bytes) -> None:
        """One HerderCommands: the answers of a herder process's herders to one state."""
        try:
            ns, ids, linear, angular = conversions.herder_commands_of_cdr(data)
        except ValueError as exc:
            self.log.warning(f"malformed HerderCommands ignored: {exc}", once=True)
            return
        keep = self._known_ids(ids, "HerderCommands")
        _, first = np.unique(ids[keep], return_index=True)
        if first.size < keep.sum():
            self.answered_twice.update(int(i) for i in np.delete(ids[keep], first))
        self._on_commands(ids[keep][first], ns, linear[keep][first], angular[keep][first])

    def _known_ids(self, ids: np.ndarray, what: str) -> np.ndarray:
        """Mask of ``ids`` that are herders of this world (0..N-1); the others are logged once each."""
        known = (ids >= 0) & (ids < self.cfg.num_herders)
        for i in ids[~known]:
            if int(i) not in self.warned_ids:
                self.warned_ids.add(int(i))
                self.log.warning(
                    f"{what} for herder id {i} ignored: this world has herders 0..{self.cfg.num_herders - 1}"
                )
        return known

    def _on_group(self, msg: HerderGroup) -> None:
        """A herder process announced the herders it runs."""
        ids = np.asarray(msg.herder_ids, dtype=np.int64)
        self.groups[msg.name] = (ids[self._known_ids(ids, f"announcement of {msg.name}")], bool(msg.group_commands))

    def _on_commands(self, ids: np.ndarray, ns: int, linear: np.ndarray, angular: np.ndarray) -> None:
        """Herders ``ids`` (K,) distinct answered the state stamped ``ns`` with ``linear`` (K, 2) a.u. and
        ``angular`` (K,) rad per lab second: holonomic herders step with linear, unicycles with
        (linear x, angular), both checked in lab units and then k times faster in the policy's time."""
        if self.finished or ids.size == 0:
            return
        now = time.monotonic()
        self.answered_twice.update(int(i) for i in ids[self.last_answer_ns[ids] == ns])
        self.last_answer_ns[ids] = ns
        u_lab = self.check(ids, np.stack((linear[:, 0], angular), axis=-1) if self.params.unicycle else linear)
        u = to_policy_speed(u_lab, self.k)
        if ns in self.pub_times:
            self.latencies.extend([now - self.pub_times[ns]] * ids.size)
        back = self.schedule.on_commands(ids, ns, u, now)
        if back.size:
            self.log.info(f"herders {back.tolist()} answered: active again")
        if isinstance(self.schedule, Lockstep):
            self._maybe_step()

    def _maybe_step(self) -> None:
        if not self.finished and self.schedule.ready():
            self._step(self.schedule.step_commands())

    def _watch_lockstep(self) -> None:
        """Mark herders inactive that have not answered the current state in time."""
        if self.finished:
            return
        late = self.schedule.expire(time.monotonic())
        if late.size:
            waited = time.monotonic() - self.schedule.published_at
            self.log.warning(f"herders {late.tolist()} silent for {waited:.2f} s: inactive (zero command)")
        # With no herder active nothing else triggers a step: run some here, keeping callbacks responsive.
        end = time.monotonic() + 0.015
        while not self.finished and not self.schedule.active.any() and time.monotonic() < end:
            self._maybe_step()
        self._maybe_step()

    def _tick_realtime(self) -> None:
        if self.finished:
            return
        commands, silent = self.schedule.tick(time.monotonic())
        if silent.size:
            self.log.warning(f"herders {silent.tolist()} silent: inactive (zero command)")
        self._step(commands)


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv if argv is None else argv
    try:
        rclpy.init(args=argv)
    except Exception as exc:  # rcl reports a malformed --params-file / --ros-args here
        return fail(PROG, f"invalid ROS arguments: {first_line(exc)}")
    node = None
    try:
        node = rclpy.create_node(PROG)
        try:
            params, cfg = declare_params(node)
            world = World(node, params, cfg)
            executor = make_executor(cfg.executor)
        except (ParamsError, NodeConfigError, ScenarioError) as exc:
            return fail(PROG, str(exc))
        except Exception as exc:  # rclpy parameter exceptions (e.g. a read-only or bad override)
            return fail(PROG, first_line(exc))
        executor.add_node(node)
        spin_while(executor, lambda: not world.finished)
        if not world.finished:
            return 130
        if world.failure is not None:
            return fail(PROG, world.failure, 1)
        end = time.monotonic() + LINGER_S
        spin_while(executor, lambda: time.monotonic() < end, 0.05)
        world.wait_for_readers(ACK_TIMEOUT_S)
        if world.never_joined:
            return fail(PROG, f"herders never joined within {cfg.startup_timeout_s:g} s: {world.never_joined}", 1)
        return 0
    except (KeyboardInterrupt, ExternalShutdownException):
        return 130
    finally:
        shutdown(node)


if __name__ == "__main__":
    sys.exit(main())
