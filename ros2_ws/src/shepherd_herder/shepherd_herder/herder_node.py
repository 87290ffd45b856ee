"""`ros2 run shepherd_herder herder --id 3 [--controller vortex]`: one decentralized herder.

Subscribes only to the world's /swarm/state and /swarm/obstacles and answers every state with
a relative ``cmd_vel`` (geometry_msgs/TwistStamped, linear.x/y in a.u./s, header.stamp copied
from the state it answers). The command is the core's
:func:`shepherd_core.selection.single_herder_command` (decentralized target selection, closest
obstacle, observation [H, T*, P]) driven by the learned policy (parameter ``model_path``,
sha256-checked) or by the vortex heuristic (``controller: vortex``).

Identity, the ROS 2 way: a read-only ``id`` parameter and the namespace ``/herder_<id>``.
``--id`` and ``--controller`` (read from the argv that ``remove_ros_args`` leaves) only set the
defaults of the ``id`` and ``controller`` parameters and of the namespace, so ``-p id:=3``,
``-r __ns:=/robot3`` and a shared ``--params-file`` (``/**:`` and per-robot blocks) work.
Parameters: id, controller (policy|vortex), model_path (default <repo>/models/driving_policy.pt,
see :func:`shepherd_core.paths.default_model_path`), params_file
(physics, default packaged shepherd.yaml; must match the world's), sensing_radius (<= 0: none),
executor (events|single), realtime and the TEST-ONLY fault_drop_rate / fault_delay_s / fault_seed
(:mod:`shepherd_sim.command_link`); all read-only (read once at start). Message fields to and from
arrays: :mod:`shepherd_sim.conversions`. Missing/corrupt model or bad parameter: one line, exit code 2.
"""

from __future__ import annotations

import argparse
import dataclasses
import math
import sys
import time
from typing import Callable

import numpy as np
import rclpy
from geometry_msgs.msg import TwistStamped
from rcl_interfaces.msg import ParameterDescriptor
from rclpy.executors import ExternalShutdownException
from rclpy.utilities import remove_ros_args
from shepherd_msgs.msg import ObstacleSet, SwarmState

from shepherd_core import registry
from shepherd_core.geometry import Obstacles
from shepherd_core.params import HerdingConfig, ParamsError, load_herding, load_params
from shepherd_core.paths import default_model_path
from shepherd_core.selection import single_herder_command
from shepherd_sim import conversions, topics
from shepherd_sim.command_link import CommandLink
from shepherd_sim.ros_common import (
    NodeConfigError,
    coerce,
    declare,
    fail,
    first_line,
    make_executor,
    shutdown,
    spin_while,
    steady_clock,
)

PROG = "herder"


def parse_cli(argv: list[str]) -> argparse.Namespace:
    """The non-ROS arguments (argv without argv[0], ROS args already removed)."""
    parser = argparse.ArgumentParser(prog=PROG, description="One decentralized shepherding herder node.")
    parser.add_argument(
        "--id",
        type=int,
        default=None,
        help="herder id: default of the 'id' parameter and of the namespace /herder_<id>",
    )
    parser.add_argument(
        "--controller",
        choices=registry.controller_names(),
        default=None,
        help="default of the 'controller' parameter (policy)",
    )
    return parser.parse_args(argv)


def create_herder_node(cli_id: int | None):
    """Create the node in the right namespace and return (node, herder id)."""
    read_only = ParameterDescriptor(
        description="herder id (the <id> of /herder_<id>/cmd_vel)", read_only=True, dynamic_typing=True
    )
    if cli_id is not None:
        node = rclpy.create_node(PROG, namespace=topics.herder_namespace(cli_id))
        return node, coerce("id", node.declare_parameter("id", cli_id, read_only).value, int)
    # No --id: the id comes from -p id:=N; the namespace from -r __ns:=..., else /herder_<id>.
    probe = rclpy.create_node(PROG)
    herder_id = coerce("id", probe.declare_parameter("id", -1, read_only).value, int)
    if herder_id < 0:
        probe.destroy_node()
        raise NodeConfigError("no herder id: pass --id N or -p id:=N")
    if probe.get_namespace() != "/":
        return probe, herder_id
    probe.destroy_node()
    node = rclpy.create_node(PROG, namespace=topics.herder_namespace(herder_id))
    return node, coerce("id", node.declare_parameter("id", herder_id, read_only).value, int)


@dataclasses.dataclass
class HerderConfig:
    """The herder's parameters besides ``id`` (all read-only: read once at start)."""

    controller: str
    model_path: str
    params_file: str
    sensing_radius: float  # a.u.; <= 0: unlimited
    herding_file: str  # idle rule settings (empty: packaged herding.yaml)
    idle_behavior: str  # overrides the file's idle_behavior where set (follow | goal_rim)
    executor: str
    world_timeout_s: float  # s of wall time without a state before "the world went silent" is logged


def declare_herder_params(node, cli_controller: str | None) -> HerderConfig:
    """Declare the herder's parameters on ``node`` (``cli_controller``: the --controller default) and return them."""
    return HerderConfig(
        controller=declare(
            node, "controller", cli_controller or "policy", "driving controller: policy | vortex", read_only=True
        ),
        model_path=declare(
            node,
            "model_path",
            str(default_model_path()),
            "TorchScript driving policy (sidecar .json next to it)",
            read_only=True,
        ),
        params_file=declare(
            node,
            "params_file",
            "",
            "physics parameters (empty: packaged shepherd.yaml); must match the world's",
            read_only=True,
        ),
        sensing_radius=declare(
            node, "sensing_radius", 0.0, "target sensing radius, a.u. (<= 0: unlimited)", read_only=True
        ),
        herding_file=declare(
            node, "herding_file", "", "idle-rule settings (empty: packaged herding.yaml)", read_only=True
        ),
        idle_behavior=declare(
            node, "idle_behavior", "", "idle rule: follow | goal_rim (empty: herding_file's)", read_only=True
        ),
        executor=declare(node, "executor", "events", "events | single", read_only=True),
        world_timeout_s=declare(
            node,
            "world_timeout_s",
            3.0,
            "s without a state before the herder logs that the world went silent",
            read_only=True,
        ),
    )


def check_herder_config(cfg: HerderConfig) -> None:
    """NodeConfigError on an out-of-range herder parameter."""
    if not (math.isfinite(cfg.world_timeout_s) and cfg.world_timeout_s > 0):
        raise NodeConfigError(
            f"parameter 'world_timeout_s' must be a positive number of seconds, got {cfg.world_timeout_s}"
        )


def load_herding_config(cfg: HerderConfig) -> HerdingConfig:
    """The idle rule of this herder: ``herding_file`` with ``idle_behavior`` overriding it where set (ParamsError if
    bad)."""
    overrides = {"idle_behavior": cfg.idle_behavior} if cfg.idle_behavior else {}
    return load_herding(cfg.herding_file or None, **overrides)


def make_controller(kind: str, model_path: str, params):
    """The driving controller (K, 6) -> (K, 2) of the registry (:mod:`shepherd_core.registry`) and
    a description for the log. NodeConfigError (one line) for an unknown name or a bad model.

    Factories import what they need (torch only for the policy, to read its weights), so a
    vortex herder and a bad-parameter error do not pay torch's import time.
    """
    if kind not in registry.CONTROLLERS:
        raise NodeConfigError(f"parameter 'controller' must be one of {', '.join(registry.CONTROLLERS)}, got {kind!r}")
    try:
        controller, record = registry.make_controller(kind, params, model_path)
    except registry.ControllerError as exc:
        raise NodeConfigError(str(exc)) from None
    what = registry.CONTROLLERS[kind].label
    if record is not None:
        net = getattr(controller, "net", None)
        what += f" {record['path']} (sha256 {record['sha256'][:12]}" + (
            f", inference kernel {net.architecture})" if net is not None else ")"
        )
    return controller, what


def obstacle_mismatch(msg: ObstacleSet, params) -> str | None:
    """One line naming the obstacle sizes (L, S, corner radius) where the world's ObstacleSet and
    this herder's params differ, or None when they agree."""
    pairs = (("obstacle_length", msg.length), ("obstacle_width", msg.width), ("corner_radius", msg.corner_radius))
    diff = [
        f"{name} {getattr(params, name):g} (world {value:g})"
        for name, value in pairs
        if not math.isclose(getattr(params, name), value, rel_tol=1e-12, abs_tol=0.0)
    ]
    if not diff:
        return None
    return (
        f"this herder's parameters disagree with the world's obstacles: {', '.join(diff)}: use the world's params_file"
    )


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


class Herder:
    """Answers each SwarmState with this herder's command."""

    def __init__(
        self,
        node,
        herder_id: int,
        controller,
        params,
        sensing_radius: float | None,
        herding: HerdingConfig,
        world_timeout_s: float = 3.0,
    ) -> None:
        self.node, self.id, self.controller, self.params = node, herder_id, controller, params
        self.sensing_radius, self.herding = sensing_radius, herding
        self.log = node.get_logger()
        self.error: str | None = None  # set on a fatal inconsistency (the process exits 2)
        self.watch = WorldWatch(self.log, world_timeout_s)
        node.create_timer(
            min(1.0, world_timeout_s / 2), lambda: self.watch.check(time.monotonic()), clock=steady_clock()
        )
        self.obstacles = None
        self.obstacles_ns = None
        self.pending = None  # a state that arrived before its episode's obstacles
        self.warned_missing = False
        self.link = CommandLink(node, herder_id)  # state QoS (realtime: freshest only) and test-only command faults
        self.error = self.error or self.link.error
        self.pub = node.create_publisher(TwistStamped, topics.CMD_VEL, topics.stream_qos())
        node.create_subscription(ObstacleSet, topics.OBSTACLES, self.on_obstacles, topics.latched_qos())
        # raw: the state arrives as CDR bytes and is read straight into arrays (conversions.swarm_arrays_cdr)
        node.create_subscription(SwarmState, topics.STATE, self.on_state, self.link.state_qos, raw=True)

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

    def on_state(self, data: bytes) -> None:
        """One serialized SwarmState: answer it with this herder's command (serialized too)."""
        if self.error is not None:
            return
        state = conversions.swarm_arrays_cdr(data)
        self.watch.on_state(state.stamp_ns, time.monotonic())
        # Step 0 opens an episode: its obstacles carry the same stamp (they may arrive second).
        if self.obstacles is None or (state.step == 0 and self.obstacles_ns != state.stamp_ns):
            self.pending = data
            return
        ids = state.herder_ids
        row = np.flatnonzero(ids == self.id)
        if row.size == 0:
            if not self.warned_missing:
                self.log.warning(
                    f"herder id {self.id} is not in the world's state (ids {ids.min()}..{ids.max()}): not answering"
                )
                self.warned_missing = True
            return
        # Herders the world marks inactive (silent, dead) are no competitors: the same rule as the evaluator's.
        u = single_herder_command(
            int(row[0]),
            self.controller,
            state.herders[None],
            state.targets[None],
            self.obstacles,
            self.params,
            sensing_radius=self.sensing_radius,
            active=state.herder_active[None],
            herding=self.herding,
            t=state.t,
        )
        self.link.publish(self.pub, conversions.command_cdr(state.stamp_ns, u))


def main(argv: list[str] | None = None) -> int:
    try:
        return _main(argv)
    except KeyboardInterrupt:  # Ctrl-C while still importing torch / starting
        return 130


def start_ros(prog: str, argv: list[str], parse: Callable[[list[str]], argparse.Namespace]) -> argparse.Namespace | int:
    """The non-ROS arguments of ``argv`` parsed by ``parse``, then rclpy initialised with ``argv``;
    on a malformed ``--ros-args`` block or params file, the exit code after a one-line error."""
    try:
        cli = parse(remove_ros_args(args=argv)[1:])
    except Exception as exc:  # remove_ros_args raises on a malformed --ros-args block
        return fail(prog, str(exc).splitlines()[0] if str(exc) else type(exc).__name__)
    try:
        rclpy.init(args=argv)
    except Exception as exc:  # malformed --params-file / --ros-args
        return fail(prog, f"invalid ROS arguments: {first_line(exc)}")
    return cli


def _main(argv: list[str] | None) -> int:
    cli = start_ros(PROG, sys.argv if argv is None else argv, parse_cli)
    if isinstance(cli, int):
        return cli
    node = None
    try:
        try:
            node, herder_id = create_herder_node(cli.id)
            cfg = declare_herder_params(node, cli.controller)
            check_herder_config(cfg)
            params = load_params(cfg.params_file or None)
            herding = load_herding_config(cfg)
            controller, what = make_controller(cfg.controller, cfg.model_path, params)
            executor = make_executor(cfg.executor)
        except (NodeConfigError, ParamsError) as exc:
            return fail(PROG, str(exc))
        except Exception as exc:  # rclpy parameter exceptions
            return fail(PROG, first_line(exc))
        herder = Herder(
            node,
            herder_id,
            controller,
            params,
            cfg.sensing_radius if cfg.sensing_radius > 0 else None,
            herding,
            cfg.world_timeout_s,
        )
        node.get_logger().info(
            f"herder {herder_id} in {node.get_namespace()} with {what}, idle rule {herding.idle_behavior}"
        )
        executor.add_node(node)
        spin_while(executor, lambda: herder.error is None)
        return 0 if herder.error is None else fail(PROG, herder.error)
    except (KeyboardInterrupt, ExternalShutdownException):
        return 0
    finally:
        shutdown(node)


if __name__ == "__main__":
    sys.exit(main())
