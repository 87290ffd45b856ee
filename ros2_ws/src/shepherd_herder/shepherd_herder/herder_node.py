"""`ros2 run shepherd_herder herder --id 3 [--controller vortex]`: one decentralized herder.

Subscribes to the world's /swarm/state and /swarm/obstacles and to the latched /swarm/estop (a
stop that zeroes every command while it holds), and answers every state with
a relative ``cmd_vel`` (geometry_msgs/TwistStamped, linear.x/y in a.u. per lab second, header.stamp copied
from the state it answers); announces itself once on the latched /swarm/herder_groups. The
answering loop is :class:`shepherd_herder.answering.Herders` with this one id: the core's
:func:`shepherd_core.selection.group_commands` (decentralized target selection, closest obstacle,
observation [H, T*, P]) driven by the learned policy (parameter ``model_path``, sha256-checked)
or by the vortex heuristic (``controller: vortex``).

Identity, the ROS 2 way: a read-only ``id`` parameter and the namespace ``/herder_<id>``.
``--id`` and ``--controller`` (read from the argv that ``remove_ros_args`` leaves) only set the
defaults of the ``id`` and ``controller`` parameters and of the namespace, so ``-p id:=3``,
``-r __ns:=/robot3`` and a shared ``--params-file`` (``/**:`` and per-robot blocks) work.
Parameters: id, controller (policy|vortex), model_path (default <repo>/models/driving_policy.pt,
see :func:`shepherd_core.paths.default_model_path`), params_file
(physics, default packaged shepherd.yaml; must match the world's), sensing_radius (<= 0: none),
state_timeout_s (s of wall time without a state before zero commands at 10 Hz, default 0.5),
require_estop (stay stopped until an e-stop owner says off; default true for robots, i.e. where
metres_per_au > 0, false for the simulated world; :mod:`shepherd_sim.safety`),
executor (events|single), realtime and the TEST-ONLY fault_drop_rate / fault_delay_s / fault_seed
(:mod:`shepherd_sim.command_link`); all read-only (read once at start). Message fields to and from
arrays: :mod:`shepherd_sim.conversions`. Missing/corrupt model or bad parameter: one line, exit code 2.
"""

from __future__ import annotations

import argparse
import dataclasses
import math
import sys
from typing import Callable

import rclpy
from rcl_interfaces.msg import ParameterDescriptor
from rclpy.executors import ExternalShutdownException
from rclpy.utilities import remove_ros_args

from shepherd_core import registry
from shepherd_core.params import HerdingConfig, ParamsError, TrackingConfig, load_herding, load_params, load_tracking
from shepherd_core.paths import default_model_path
from shepherd_core.unicycle import command_limit
from shepherd_herder.answering import Herders
from shepherd_sim import topics
from shepherd_sim.safety import SafetyConfig, declare_safety_params
from shepherd_sim.ros_common import (
    NodeConfigError,
    coerce,
    declare,
    fail,
    first_line,
    make_executor,
    shutdown,
    spin_while,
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
    idle_behavior: str  # overrides the file's idle_behavior where set (a registered idle rule)
    executor: str
    world_timeout_s: float  # s of wall time without a state before "the world went silent" is logged
    tracking_file: str = ""  # unicycle tracking law (empty: packaged unicycle.yaml)
    cmd_vel_stamped: bool = True  # False: plain Twist on cmd_vel (a robot base; the world reads TwistStamped)
    metres_per_au: float = 0.0  # > 0: cmd_vel linear in m/s (robots); 0: a.u./s; per lab second (time_scale)
    collision_guard: str = ""  # overrides the file's collision_guard where set (a registered guard or auto)
    safety: SafetyConfig = dataclasses.field(default_factory=SafetyConfig)  # e-stop and watchdog


def declare_herder_params(node, cli_controller: str | None) -> HerderConfig:
    """Declare the herder's parameters on ``node`` (``cli_controller``: the --controller default) and return them."""
    cfg = HerderConfig(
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
            node,
            "idle_behavior",
            "",
            "idle rule: search | follow | contain | press | goal_rim (empty: herding_file's)",
            read_only=True,
        ),
        executor=declare(node, "executor", "events", "events | single", read_only=True),
        world_timeout_s=declare(
            node,
            "world_timeout_s",
            3.0,
            "s without a state before the herder logs that the world went silent",
            read_only=True,
        ),
        tracking_file=declare(
            node,
            "tracking_file",
            "",
            "unicycle herders: how the holonomic command becomes (v, omega) (empty: packaged unicycle.yaml)",
            read_only=True,
        ),
        cmd_vel_stamped=declare(
            node,
            "cmd_vel_stamped",
            True,
            "true: TwistStamped on cmd_vel (the world's form); false: plain Twist (for a robot base)",
            read_only=True,
        ),
        metres_per_au=declare(
            node,
            "metres_per_au",
            0.0,
            "> 0: cmd_vel linear velocities in m/s (robots: the lab's scale, m per a.u.); 0: a.u./s (the world)",
            read_only=True,
        ),
        collision_guard=declare(
            node,
            "collision_guard",
            "",
            "collision guard: auto | none | barrier (empty: herding_file's)",
            read_only=True,
        ),
    )
    cfg.safety = declare_safety_params(node, cfg.metres_per_au > 0)
    return cfg


def check_herder_config(cfg: HerderConfig) -> None:
    """NodeConfigError on an out-of-range herder parameter."""
    if not (math.isfinite(cfg.metres_per_au) and cfg.metres_per_au >= 0):
        raise NodeConfigError(f"parameter 'metres_per_au' must be >= 0 (0: a.u./s), got {cfg.metres_per_au}")
    if not (math.isfinite(cfg.world_timeout_s) and cfg.world_timeout_s > 0):
        raise NodeConfigError(
            f"parameter 'world_timeout_s' must be a positive number of seconds, got {cfg.world_timeout_s}"
        )
    cfg.safety.check()


def load_tracking_config(cfg: HerderConfig) -> TrackingConfig:
    """The unicycle tracking law of this herder: ``tracking_file`` or the packaged one (ParamsError if bad)."""
    return load_tracking(cfg.tracking_file or None)


def load_herding_config(cfg: HerderConfig) -> HerdingConfig:
    """The idle rule and collision guard of this herder: ``herding_file`` with ``idle_behavior`` and
    ``collision_guard`` overriding it where set (ParamsError if bad)."""
    overrides = {"idle_behavior": cfg.idle_behavior} if cfg.idle_behavior else {}
    if cfg.collision_guard:
        overrides["collision_guard"] = cfg.collision_guard
    return load_herding(cfg.herding_file or None, **overrides)


def make_controller(kind: str, model_path: str, params, limit: str = "box"):
    """The driving controller (K, 6) -> (K, 2) of the registry (:mod:`shepherd_core.registry`), its
    command limited by ``limit`` (box or disc, :func:`shepherd_core.unicycle.command_limit`), and
    a description for the log. NodeConfigError (one line) for an unknown name or a bad model.

    Factories import what they need (torch only for a policy file not read before on this machine:
    controllers/policy_cache.py), so a vortex herder, a known policy and a bad-parameter error do not
    pay torch's import time.
    """
    if kind not in registry.CONTROLLERS:
        raise NodeConfigError(f"parameter 'controller' must be one of {', '.join(registry.CONTROLLERS)}, got {kind!r}")
    try:
        controller, record = registry.make_controller(kind, params, model_path, limit)
    except registry.ControllerError as exc:
        raise NodeConfigError(str(exc)) from None
    what = registry.CONTROLLERS[kind].label
    if record is not None:
        net = getattr(controller, "net", None)
        what += f" {record['path']} (sha256 {record['sha256'][:12]}" + (
            f", inference kernel {net.architecture})" if net is not None else ")"
        )
    return controller, what


class Herder(Herders):
    """One herder: answers each SwarmState with its command on ``cmd_vel`` (relative to the node's namespace)."""

    def __init__(
        self,
        node,
        herder_id: int,
        controller,
        params,
        sensing_radius: float | None,
        herding: HerdingConfig,
        world_timeout_s: float = 3.0,
        stamped: bool = True,
        tracking: TrackingConfig | None = None,
        metres_per_au: float = 0.0,
        safety: SafetyConfig | None = None,
    ) -> None:
        super().__init__(
            node,
            [herder_id],
            controller,
            params,
            sensing_radius,
            herding,
            world_timeout_s,
            [topics.CMD_VEL],
            stamped,
            tracking,
            metres_per_au,
            safety,
        )
        self.id = herder_id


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
            tracking = load_tracking_config(cfg)
            controller, what = make_controller(cfg.controller, cfg.model_path, params, command_limit(params, tracking))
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
            cfg.cmd_vel_stamped,
            tracking,
            cfg.metres_per_au,
            cfg.safety,
        )
        kind = f"unicycle ({tracking.law}, offset {tracking.offset:g} a.u.)" if params.unicycle else "holonomic"
        node.get_logger().info(
            f"herder {herder_id} in {node.get_namespace()} with {what}, idle rule {herding.idle_behavior}, {kind}"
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
