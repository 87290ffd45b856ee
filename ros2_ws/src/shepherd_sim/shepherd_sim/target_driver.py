"""`ros2 run shepherd_sim target_driver`: drives a lab's target robots by the core's target law.

Reads ``/swarm/state`` (shepherd_msgs/SwarmState, the pose bridge's; freshest only) and the latched
``/swarm/obstacles``, and at ``rate_hz`` (steady clock; default ``target_command_rate`` of
params_file, Hz of lab time) publishes for each target id ``/target_<id>/cmd_vel``
(geometry_msgs/TwistStamped, frame "world", header.stamp the answered state's; or plain Twist with
``cmd_vel_stamped: false``): linear.x = v, angular.z = omega, the rest zero. The command is the
physics' driver law (:func:`shepherd_core.target_robots.target_commands`, the functions the core's
step runs): the velocity {beta sum (lambda - d) d/|d| + F_o + contact}_{v_T} plus a held noise
velocity, tracked by the point-offset law (``tracking_file``, default unicycle.yaml) into
(v, omega) within the unicycle limits of params_file. Units: v goes out in m/s (a.u. per lab
second times ``metres_per_au``; 0: a.u. per lab second), omega in rad per lab second; lab second:
the policy's second times the time scale k (``time_scale``), so both are the policy's divided by k.

Noise: standard normals from ``numpy.random.default_rng(seed)``, one (M, 2) draw per command; a
draw becomes the held noise velocity every :func:`shepherd_core.target_robots.noise_commands`
commands (the core's noise period in lab seconds at this rate) and is held in between, as in the
core. Its size is params_file's ``target_noise_gain``, calibrated per time scale with
``python -m shepherd_core.studies.robot_diffusion --calibrate``.

Which targets: ``targets`` (integer list; unset: every target the state carries), matched against
the state's ``target_ids`` (the pose bridge's layout ids; an empty field: 0 .. M - 1). A target
the state marks inactive (``target_active`` false: its pose is stale in the bridge) gets zero; so
does a listed id the state lacks, and every target while the state carries no ``target_yaw``.

Safety (:mod:`shepherd_sim.safety`): zero for every target while the e-stop (``/swarm/estop``)
holds; ``require_estop`` (default true where metres_per_au > 0, i.e. robots) starts stopped until
an e-stop owner says off; zero at 10 Hz while the newest state is older than ``state_timeout_s``.
Nothing is published before the first state and its obstacles.

Only robot targets (params_file ``target_model: unicycle_robots``) have a driver: ``points`` is the
paper's diffusing point model, with no command law to send a robot; the node refuses it. Robots
without a turn limit (holonomic-like) are unicycles with a large ``omega_max``.

Parameters (all read-only): params_file, tracking_file, metres_per_au, rate_hz, seed, targets,
cmd_topic (with ``{id}``), cmd_vel_stamped, executor, state_timeout_s, require_estop. Bad
parameter, or obstacles of other sizes than params_file's: one line on stderr, exit 2. Stopped by
SIGINT/SIGTERM: a line of counts, and exit 0, or 1 with one line when it never drove (no state or no
obstacles ever came).
"""

from __future__ import annotations

import dataclasses
import math
import sys
import time
from typing import Sequence

import numpy as np
import rclpy
from geometry_msgs.msg import Twist, TwistStamped
from rcl_interfaces.msg import ParameterDescriptor
from rclpy.executors import ExternalShutdownException
from rclpy.parameter import Parameter
from rclpy.publisher import Publisher
from shepherd_msgs.msg import ObstacleSet, SwarmState

from shepherd_core.geometry import Obstacles
from shepherd_core.params import Params, ParamsError, TrackingConfig, load_params, load_tracking
from shepherd_core.target_robots import DriverState, noise_commands, target_commands
from shepherd_core.time_scale import to_lab_speed
from shepherd_sim import conversions, topics
from shepherd_sim.ros_common import (
    NodeConfigError,
    declare,
    fail,
    first_line,
    make_executor,
    shutdown,
    spin_while,
    steady_clock,
)
from shepherd_sim.safety import Safety, SafetyConfig, declare_safety_params

PROG = "target_driver"


@dataclasses.dataclass
class DriverConfig:
    """The driver's parameters (read once at start)."""

    params_file: str = ""
    tracking_file: str = ""
    metres_per_au: float = 0.0  # > 0: linear.x in m/s; 0: a.u. per lab second
    rate_hz: float = 0.0  # commands per second (steady clock); declared with default target_command_rate
    seed: int = 0
    targets: tuple[int, ...] | None = None  # None: every target of the state
    cmd_topic: str = "/target_{id}/cmd_vel"
    cmd_vel_stamped: bool = True
    executor: str = "events"
    safety: SafetyConfig = dataclasses.field(default_factory=SafetyConfig)


def declare_driver_params(node) -> tuple[Params, TrackingConfig, DriverConfig]:
    """Declare every parameter on ``node`` (read-only) and return the physics, the tracking law and
    the knobs; NodeConfigError / ParamsError (one line) on a bad value."""
    params_file = declare(node, "params_file", "", "physics (empty: packaged shepherd.yaml)", read_only=True)
    params = load_params(params_file or None)
    if not params.robot_targets:
        raise NodeConfigError(
            f"params_file has target_model '{params.target_model}': the target driver drives robot targets "
            "(set target_model: unicycle_robots)"
        )
    cfg = DriverConfig(
        params_file=params_file,
        tracking_file=declare(
            node, "tracking_file", "", "point-offset tracking law (empty: packaged unicycle.yaml)", read_only=True
        ),
        metres_per_au=declare(
            node, "metres_per_au", 0.0, "> 0: linear.x in m/s (m per a.u.); 0: a.u. per lab second", read_only=True
        ),
        rate_hz=declare(
            node, "rate_hz", float(params.target_command_rate), "commands per second (lab time)", read_only=True
        ),
        seed=declare(node, "seed", 0, "seed of the noise draws", read_only=True),
        cmd_topic=declare(node, "cmd_topic", DriverConfig.cmd_topic, "command topic, {id}: the target id", True),
        cmd_vel_stamped=declare(node, "cmd_vel_stamped", True, "true: TwistStamped; false: plain Twist", True),
        executor=declare(node, "executor", "events", "events | single", read_only=True),
    )
    ids = node.declare_parameter(
        "targets",
        Parameter.Type.INTEGER_ARRAY,
        ParameterDescriptor(description="target ids to drive (unset: every target of the state)", read_only=True),
    ).value
    cfg.targets = None if ids is None else tuple(int(i) for i in ids)
    cfg.safety = declare_safety_params(node, cfg.metres_per_au > 0)
    check_driver_config(cfg)
    return params, load_tracking(cfg.tracking_file or None), cfg


def check_driver_config(cfg: DriverConfig) -> None:
    """NodeConfigError (one line) on an out-of-range parameter."""
    if not (math.isfinite(cfg.metres_per_au) and cfg.metres_per_au >= 0):
        raise NodeConfigError(
            f"parameter 'metres_per_au' must be >= 0 (0: a.u. per lab second), got {cfg.metres_per_au}"
        )
    if not (math.isfinite(cfg.rate_hz) and cfg.rate_hz > 0):
        raise NodeConfigError(
            f"parameter 'rate_hz' must be a positive number of commands per second, got {cfg.rate_hz}"
        )
    if cfg.seed < 0:
        raise NodeConfigError(f"parameter 'seed' must be >= 0, got {cfg.seed}")
    if cfg.targets is not None and min(cfg.targets, default=0) < 0:
        raise NodeConfigError(f"parameter 'targets' must be target ids >= 0, got {list(cfg.targets)}")
    try:
        ok = "{id}" in cfg.cmd_topic and cfg.cmd_topic.format(id=0) != cfg.cmd_topic.format(id=1)
    except (KeyError, IndexError, ValueError):
        ok = False
    if not ok:
        raise NodeConfigError(f"parameter 'cmd_topic' must be a topic with '{{id}}' in it, got {cfg.cmd_topic!r}")
    make_executor(cfg.executor)  # NodeConfigError on an unknown name
    cfg.safety.check()


class TargetDriver:
    """The driver on ``node``: state and obstacles in, one command per target at ``cfg.rate_hz``."""

    def __init__(self, node, params: Params, tracking: TrackingConfig, cfg: DriverConfig) -> None:
        self.node, self.params, self.tracking, self.cfg = node, params, tracking, cfg
        self.log = node.get_logger()
        self.error: str | None = None  # fatal (exit 2): obstacles of another size
        self.linear_scale = cfg.metres_per_au if cfg.metres_per_au > 0 else 1.0
        self.hold = noise_commands(params, cfg.rate_hz)
        self.rng = np.random.default_rng(cfg.seed)
        self.state: conversions.SwarmArrays | None = None
        self.obstacles: Obstacles | None = None
        self.driver: DriverState | None = None
        self.last_step = -1
        self.pubs: dict[int, Publisher] = {}
        self.warned: set[str] = set()
        self.sent = self.zeros = 0  # commands published: all, zero ones
        self.msg_type = TwistStamped if cfg.cmd_vel_stamped else Twist
        for i in cfg.targets or ():
            self._publisher(i)
        self.safety = Safety(node, cfg.safety, self.publish_zero)
        node.create_subscription(ObstacleSet, topics.OBSTACLES, self.on_obstacles, topics.latched_qos())
        node.create_subscription(SwarmState, topics.STATE, self.on_state, topics.fresh_qos(), raw=True)
        node.create_timer(1.0 / cfg.rate_hz, self.tick, clock=steady_clock())

    def _publisher(self, target_id: int) -> Publisher:
        """The command publisher of ``target_id`` (created on first use)."""
        if target_id not in self.pubs:
            topic = self.cfg.cmd_topic.format(id=target_id)
            self.pubs[target_id] = self.node.create_publisher(self.msg_type, topic, topics.stream_qos())
        return self.pubs[target_id]

    def _warn_once(self, key: str, text: str) -> None:
        if key not in self.warned:
            self.warned.add(key)
            self.log.warning(text)

    def on_obstacles(self, msg: ObstacleSet) -> None:
        """The latched obstacle set (sizes checked against params_file: a mismatch is fatal)."""
        mismatch = conversions.obstacle_mismatch(msg, self.params, "the target driver")
        if mismatch is not None:
            self.error = mismatch
            return
        centers, yaw = conversions.obstacle_arrays(msg)
        self.obstacles = Obstacles(centers[None], yaw[None])

    def on_state(self, data: bytes) -> None:
        """One serialized SwarmState: kept as the newest (a new episode or target count restarts the drivers)."""
        self.safety.on_state()
        state = conversions.swarm_arrays_cdr(data)
        m = len(state.targets)
        if self.driver is None or len(self.driver.direction) != m or state.step < self.last_step:
            self.driver = DriverState.start(m)
        self.last_step, self.state = state.step, state
        for i in state.ids_of_targets() if self.cfg.targets is None else ():
            self._publisher(int(i))

    def commands(self, state: conversions.SwarmArrays) -> tuple[np.ndarray, np.ndarray]:
        """The state's targets' ids (M,) and commands (M, 2) (v, omega) per lab second (v in m/s where
        metres_per_au > 0): the core's law, zero for inactive targets and while the e-stop holds."""
        ids, m = state.ids_of_targets(), len(state.targets)
        vw = np.zeros((m, 2))
        if self.safety.stopped:
            return ids, vw
        if state.target_yaw is None or len(state.target_yaw) != m:
            self._warn_once("yaw", "the state carries no target_yaw (target headings): every target gets zero")
            return ids, vw
        draw = self.rng.standard_normal((m, 2))
        herders, targets, yaw = state.herders, state.targets, state.target_yaw
        vw = target_commands(
            herders, targets, yaw, self.obstacles, self.params, self.driver, draw, self.tracking, self.hold
        )
        vw[~state.targets_active()] = 0.0
        k = self.params.time_scale
        vw[:, 0] = to_lab_speed(vw[:, 0], k) * self.linear_scale
        vw[:, 1] = to_lab_speed(vw[:, 1], k)
        return ids, vw

    def tick(self) -> None:
        """The command timer: one command per target from the newest state."""
        if self.error is not None or self.state is None or self.safety.settling():
            return
        if self.safety.watchdog.check(time.monotonic()):  # stale: Safety's timer sends the zeros
            return
        if self.obstacles is None:
            self._warn_once("obstacles", f"a state but no {topics.OBSTACLES} yet: waiting for it")
            return
        state = self.state
        ids, vw = self.commands(state)
        rows = {int(i): r for r, i in enumerate(ids)}
        for i in ids if self.cfg.targets is None else self.cfg.targets:
            r = rows.get(int(i))
            if r is None:
                self._warn_once(f"id{i}", f"target {i} is not in the state (ids {ids.tolist()}): sending it zero")
            self._send(int(i), state.stamp_ns, (0.0, 0.0) if r is None else vw[r])

    def _send(self, target_id: int, stamp_ns: int, vw: Sequence[float]) -> None:
        """Publish (v, omega) ``vw`` (lab units) to ``target_id``, stamped ``stamp_ns``."""
        v, w = float(vw[0]), float(vw[1])
        data = (
            conversions.command_cdr(stamp_ns, (v, 0.0), angular_z=w)
            if self.cfg.cmd_vel_stamped
            else conversions.twist_cdr((v, 0.0), w)
        )
        self._publisher(target_id).publish(data)
        self.sent += 1
        self.zeros += int(v == 0.0 and w == 0.0)

    def publish_zero(self) -> None:
        """One zero command on every target's topic, stamped with the system clock (the watchdog's)."""
        ns = time.time_ns()
        for i in list(self.pubs):
            self._send(i, ns, (0.0, 0.0))

    def faults(self) -> list[str]:
        """What kept the run from driving (one line each): no state, or no obstacles, ever."""
        if self.state is None:
            return [f"no state ever came on {topics.STATE}: no target was driven"]
        if self.obstacles is None and self.error is None:
            return [f"no obstacles ever came on {topics.OBSTACLES}: no target was driven"]
        return []

    def describe(self) -> str:
        """One line for the log: what it drives, where, at which rate and units."""
        which = "every target of the state" if self.cfg.targets is None else f"targets {list(self.cfg.targets)}"
        unit = f"m/s at {self.cfg.metres_per_au:g} m/a.u." if self.cfg.metres_per_au > 0 else "a.u. per lab s"
        return (
            f"driving {which} on {self.cfg.cmd_topic} at {self.cfg.rate_hz:g} Hz ({unit}, rad per lab s, "
            f"time scale {self.params.time_scale:g}); noise held {self.hold} commands, seed {self.cfg.seed}"
        )


def stopped_code(driver: TargetDriver | None) -> int:
    """The exit code of a stopped driver: 2 after a fatal error, 1 after one line naming the run's
    faults (it never drove), else 0."""
    if driver is None:
        return 0
    if driver.error is not None:
        return fail(PROG, driver.error)
    faults = driver.faults()
    return fail(PROG, "; ".join(faults), 1) if faults else 0


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv if argv is None else argv
    try:
        rclpy.init(args=argv)
    except Exception as exc:  # malformed --ros-args / --params-file
        return fail(PROG, f"invalid ROS arguments: {first_line(exc)}")
    node = driver = None
    try:
        node = rclpy.create_node(PROG)
        try:
            params, tracking, cfg = declare_driver_params(node)
            executor = make_executor(cfg.executor)
            driver = TargetDriver(node, params, tracking, cfg)
        except (ParamsError, NodeConfigError) as exc:
            return fail(PROG, str(exc))
        except Exception as exc:  # rclpy parameter exceptions (a read-only or badly typed override)
            return fail(PROG, first_line(exc))
        node.get_logger().info(driver.describe())
        executor.add_node(node)
        spin_while(executor, lambda: driver.error is None)
        return stopped_code(driver)
    except (KeyboardInterrupt, ExternalShutdownException):
        return stopped_code(driver)
    finally:
        if driver is not None:
            line = f"stopped after {driver.sent} commands ({driver.zeros} zero)"
            if rclpy.ok():
                node.get_logger().info(line)
            else:  # a signal already shut the context down (rosout is gone)
                print(f"{PROG}: {line}", flush=True)
        shutdown(node)


if __name__ == "__main__":
    sys.exit(main())
