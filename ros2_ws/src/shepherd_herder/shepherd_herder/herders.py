"""`python -m shepherd_herder.herders --ids 0-99`: many herder nodes in one process (composition).

The ROS composition pattern for simulating a large fleet on one host: one process, one rclpy
context (one DDS participant), one executor, and one node per herder, each in its own namespace
``/herder_<id>`` with its own subscriptions, publisher and decision (a :class:`Herder`, exactly
as in a one-herder process). Nothing is shared between the nodes but the loaded controller (the
policy's weights) and the physics parameters, both read-only. A herder process per robot stays
the deployment form (`ros2 run shepherd_herder herder --id N`).

Arguments: ``--ids`` (ranges and lists: ``0-9``, ``0,2,5-7``), ``--controller policy|vortex``;
``--ros-args -p name:=value`` sets the herder parameters of every node (model_path, params_file,
sensing_radius, executor, world_timeout_s; not ``id``, which each node gets from ``--ids``).
Exit 0 when stopped, 2 on a bad argument or model, or when a node's parameters disagree with
the world's obstacles (one line naming the herder and the sizes).
"""

from __future__ import annotations

import argparse
import sys

import rclpy
from rcl_interfaces.msg import ParameterDescriptor
from rclpy.executors import ExternalShutdownException

from shepherd_core import registry
from shepherd_core.params import ParamsError, load_params
from shepherd_herder.herder_node import (
    Herder,
    check_herder_config,
    declare_herder_params,
    load_herding_config,
    make_controller,
    start_ros,
)
from shepherd_herder.herder_node import PROG as NODE_NAME
from shepherd_sim import topics
from shepherd_sim.ros_common import NodeConfigError, fail, first_line, make_executor, spin_while

PROG = "herders"


def parse_ids(text: str) -> list[int]:
    """'0-3,7' -> [0, 1, 2, 3, 7]; ValueError (one line) on anything else or a repeated id."""
    ids: list[int] = []
    for part in text.split(","):
        lo, sep, hi = part.strip().partition("-")
        if not lo.isdigit() or (sep and not hi.isdigit()):
            raise ValueError(f"--ids: {part!r} is not an id or a range a-b of ids >= 0")
        first, last = int(lo), int(hi) if sep else int(lo)
        if last < first:
            raise ValueError(f"--ids: empty range {part!r}")
        ids += range(first, last + 1)
    if len(set(ids)) != len(ids):
        raise ValueError(f"--ids {text!r} names an id twice")
    return ids


def parse_cli(argv: list[str]) -> argparse.Namespace:
    """The non-ROS arguments (argv without argv[0], ROS args already removed)."""
    ap = argparse.ArgumentParser(
        prog=PROG, description="Many decentralized herder nodes in one process (one node per herder)."
    )
    ap.add_argument("--ids", required=True, help="herder ids: ranges and lists, e.g. 0-99 or 0,2,5-7")
    ap.add_argument(
        "--controller",
        choices=registry.controller_names(),
        default=None,
        help="default of every node's 'controller' parameter (policy)",
    )
    args = ap.parse_args(argv)
    try:
        args.ids = parse_ids(args.ids)
    except ValueError as exc:
        ap.error(str(exc))
    return args


def create_nodes(ids: list[int]) -> list:
    """One node named 'herder' per id, in /herder_<id>, with its read-only 'id' parameter."""
    nodes = []
    for i in ids:
        node = rclpy.create_node(NODE_NAME, namespace=topics.herder_namespace(i))
        node.declare_parameter(
            "id",
            i,
            ParameterDescriptor(
                description="herder id (the <id> of /herder_<id>/cmd_vel)", read_only=True, dynamic_typing=True
            ),
        )
        nodes.append(node)
    return nodes


def main(argv: list[str] | None = None) -> int:
    try:
        return _main(sys.argv if argv is None else argv)
    except KeyboardInterrupt:  # Ctrl-C while importing torch / starting
        return 130


def _main(argv: list[str]) -> int:
    cli = start_ros(PROG, argv, parse_cli)
    if isinstance(cli, int):
        return cli
    nodes: list = []
    try:
        try:
            nodes = create_nodes(cli.ids)
            configs = [declare_herder_params(node, cli.controller) for node in nodes]
            cfg = configs[0]
            check_herder_config(cfg)
            if any(c != cfg for c in configs):
                raise NodeConfigError("per-node herder parameters differ: run such herders in their own processes")
            params = load_params(cfg.params_file or None)
            herding = load_herding_config(cfg)
            controller, what = make_controller(
                cfg.controller, cfg.model_path, params
            )  # loaded once: the shared weights
            executor = make_executor(cfg.executor)
        except (NodeConfigError, ParamsError) as exc:
            return fail(PROG, str(exc))
        except Exception as exc:  # rclpy parameter exceptions
            return fail(PROG, first_line(exc))
        radius = cfg.sensing_radius if cfg.sensing_radius > 0 else None
        herders = [
            Herder(node, i, controller, params, radius, herding, cfg.world_timeout_s) for node, i in zip(nodes, cli.ids)
        ]
        for node in nodes:
            executor.add_node(node)
        nodes[0].get_logger().info(f"{len(herders)} herders {cli.ids[0]}..{cli.ids[-1]} in one process with {what}")
        spin_while(executor, lambda: all(h.error is None for h in herders))
        errors = [f"herder {h.id}: {h.error}" for h in herders if h.error is not None]
        return fail(PROG, errors[0]) if errors else 0
    except (KeyboardInterrupt, ExternalShutdownException):
        return 0
    finally:
        for node in nodes:
            node.destroy_node()
        rclpy.try_shutdown()


if __name__ == "__main__":
    sys.exit(main())
