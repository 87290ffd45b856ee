"""`python -m shepherd_herder.herders --ids 0-49`: many herders in one process, for simulated fleets.

One process, one node (``/herders_<first id>``), one state subscription and one parse per state,
fanned out to the process's herders: :class:`shepherd_herder.answering.Herders` computes all their
commands in one call (:func:`shepherd_core.selection.group_commands`: one selection, one inference
kernel call on the rows with a target, one idle-rule call), each exactly the command that herder
alone would send. Nothing passes between the herders; they share the loaded controller (the
policy's weights) and the physics parameters, both read-only. The answers go out as one
shepherd_msgs/HerderCommands per state on /swarm/commands (parameter ``group_commands``, default
true), or, with ``group_commands:=false``, each on its herder's /herder_<id>/cmd_vel as a
``ros2 run shepherd_herder herder`` would send it. A herder process per robot stays the
deployment form (`ros2 run shepherd_herder herder --id N`).

Arguments: ``--ids`` (ranges and lists: ``0-9``, ``0,2,5-7``), ``--controller policy|vortex``;
``--ros-args -p name:=value`` sets the herder parameters, shared by every herder of the process
(model_path, params_file, sensing_radius, executor, world_timeout_s, realtime, ...: see
:mod:`shepherd_herder.herder_node`) and ``group_commands``. Exit 0 when stopped, 2 on a bad
argument or model, or when the parameters disagree with the world's obstacles (one line).
"""

from __future__ import annotations

import argparse
import sys

import rclpy
from rclpy.executors import ExternalShutdownException

from shepherd_core import registry
from shepherd_core.params import ParamsError, load_params
from shepherd_core.unicycle import command_limit
from shepherd_herder.answering import Herders
from shepherd_herder.herder_node import (
    check_herder_config,
    declare_herder_params,
    load_herding_config,
    load_tracking_config,
    make_controller,
    start_ros,
)
from shepherd_sim import topics
from shepherd_sim.ros_common import NodeConfigError, declare, fail, first_line, make_executor, shutdown, spin_while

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


def main(argv: list[str] | None = None) -> int:
    try:
        return _main(sys.argv if argv is None else argv)
    except KeyboardInterrupt:  # Ctrl-C while importing torch / starting
        return 130


def _main(argv: list[str]) -> int:
    cli = start_ros(PROG, argv, parse_cli)
    if isinstance(cli, int):
        return cli
    node = None
    try:
        try:
            node = rclpy.create_node(f"herders_{cli.ids[0]}")
            cfg = declare_herder_params(node, cli.controller)
            group = declare(
                node,
                "group_commands",
                True,
                "true: all answers in one HerderCommands on /swarm/commands; false: each on /herder_<id>/cmd_vel",
                read_only=True,
            )
            check_herder_config(cfg)
            params = load_params(cfg.params_file or None)
            herding = load_herding_config(cfg)
            tracking = load_tracking_config(cfg)
            limit = command_limit(params, tracking)
            # loaded once: the process's herders share the weights
            controller, what = make_controller(cfg.controller, cfg.model_path, params, limit)
            executor = make_executor(cfg.executor)
        except (NodeConfigError, ParamsError) as exc:
            return fail(PROG, str(exc))
        except Exception as exc:  # rclpy parameter exceptions
            return fail(PROG, first_line(exc))
        radius = cfg.sensing_radius if cfg.sensing_radius > 0 else None
        cmd_topics = None if group else [topics.herder_cmd_topic(i) for i in cli.ids]
        herders = Herders(
            node,
            cli.ids,
            controller,
            params,
            radius,
            herding,
            cfg.world_timeout_s,
            cmd_topics,
            cfg.cmd_vel_stamped,
            tracking,
            cfg.metres_per_au,
            safety=cfg.safety,
        )
        executor.add_node(node)
        node.get_logger().info(
            f"{len(cli.ids)} herders {cli.ids[0]}..{cli.ids[-1]} in one process with {what}, idle rule "
            f"{herding.idle_behavior}, answering on {topics.COMMANDS if group else 'each /herder_<id>/cmd_vel'}"
        )
        spin_while(executor, lambda: herders.error is None)
        return fail(PROG, herders.error) if herders.error is not None else 0
    except (KeyboardInterrupt, ExternalShutdownException):
        return 0
    finally:
        shutdown(node)


if __name__ == "__main__":
    sys.exit(main())
