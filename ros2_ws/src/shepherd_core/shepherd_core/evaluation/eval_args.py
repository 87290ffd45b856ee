"""Command-line flags shared by the evaluator and the studies, and their defaults: seeds,
controllers, model, chunking and workers, idle rule, sensing radius, unicycle herders and their
tracking law, the lab keys (time scale, bodies, robot targets) and the collision guard."""

from __future__ import annotations

import argparse
import math
import os
from typing import Any

from shepherd_core import registry
from shepherd_core.paths import default_model_path

DEFAULT_MODEL = default_model_path()
DEFAULT_WORKERS = os.cpu_count() or 1  # one process per core


def parse_radius(text: str) -> float | None:
    """'inf' -> None (unlimited sensing), else a float."""
    value = float(text)
    return None if math.isinf(value) else value


def add_common_args(parser: argparse.ArgumentParser) -> None:
    """Flags shared by the evaluator and the studies."""
    parser.add_argument("--seed", type=int, default=0, help="first seed; episodes use seeds S..S+E-1 (default 0)")
    parser.add_argument(
        "--controller",
        choices=(*registry.controller_names(), "both"),
        default="both",
        help="one controller or both (every registered one)",
    )
    parser.add_argument(
        "--model",
        default=str(DEFAULT_MODEL),
        help="TorchScript file of the policy controller (default models/driving_policy.pt)",
    )
    parser.add_argument(
        "--max-steps",
        type=int,
        default=None,
        help="episode limit in steps (default params.episode_steps_multi = 30000)",
    )
    parser.add_argument(
        "--chunk",
        type=int,
        default=128,
        help=(
            "slots of each worker's BatchSim: a slot whose episode ends takes the next seed "
            "(default %(default)s; results do not depend on it)"
        ),
    )
    parser.add_argument(
        "--workers",
        type=int,
        default=DEFAULT_WORKERS,
        help=f"worker processes, each running its share of the seeds (default {DEFAULT_WORKERS}: one per core)",
    )
    parser.add_argument(
        "--idle-behavior",
        choices=registry.idle_rule_names(),
        default=None,
        help="idle rule (default: config/herding.yaml's, search; goal_rim: the paper's)",
    )
    parser.add_argument("--herding-file", default=None, help="idle rules' settings (default: config/herding.yaml)")
    parser.add_argument("--no-progress", action="store_true", help="no progress bar")


TRACKING_FLAGS = (
    "law",
    "offset",
    "reverse",
    "reverse_hysteresis",
    "slow_on_turn",
    "heading_gain",
    "observe",
    "command_limit",
)


def add_unicycle_args(parser: argparse.ArgumentParser) -> None:
    """--herder-model, --omega-max, --unicycle-speed and the tracking law's knobs (default: the files')."""
    parser.add_argument("--herder-model", choices=("holonomic", "unicycle"), default=None, help="(shepherd.yaml)")
    parser.add_argument("--omega-max", type=float, default=None, help="unicycle turn rate limit, rad/s (default 2.84)")
    parser.add_argument(
        "--unicycle-speed", type=float, default=None, help="unicycle v_max, a.u./s (default 0: v_H, shepherd.yaml)"
    )
    parser.add_argument("--law", choices=("point_offset", "heading"), default=None, help="tracking law (unicycle.yaml)")
    parser.add_argument("--offset", type=float, default=None, help="point-offset l, a.u. (unicycle.yaml)")
    parser.add_argument("--reverse", action=argparse.BooleanOptionalAction, default=None, help="drive backwards")
    parser.add_argument(
        "--reverse-hysteresis", type=float, default=None, help="flip direction beyond acos(-h) off it (unicycle.yaml)"
    )
    parser.add_argument("--slow-on-turn", action=argparse.BooleanOptionalAction, default=None, help="keep curvature")
    parser.add_argument("--heading-gain", type=float, default=None, help="heading law's gain, 1/s")
    parser.add_argument("--observe", choices=("axle", "offset"), default=None, help="position the policy sees")
    parser.add_argument(
        "--command-limit", choices=("box", "disc"), default=None, help="limit each axis or the norm (unicycle.yaml)"
    )


LAB_FLAGS = (
    "time_scale",
    "herder_radius",
    "target_radius",
    "target_model",
    "target_noise_gain",
    "target_guard",
    "target_guard_margin",
    "target_guard_herders",
    "loop_delay_s",
)


def add_lab_args(parser: argparse.ArgumentParser) -> None:
    """--time-scale, --herder-radius, --target-radius, --target-model, --target-noise-gain,
    --target-guard, --target-guard-margin, --target-guard-herders, --loop-delay-s: the lab keys of shepherd.yaml
    (default: the file's; docs/real-robots.md)."""
    parser.add_argument(
        "--time-scale", type=float, default=None, help="k >= 1: lab time = k x the policy's time (default 1)"
    )
    parser.add_argument("--herder-radius", type=float, default=None, help="herder body radius, a.u. (default 0)")
    parser.add_argument("--target-radius", type=float, default=None, help="target body radius, a.u. (default 0)")
    parser.add_argument(
        "--target-model",
        choices=("points", "unicycle_robots"),
        default=None,
        help="targets: the paper's diffusing points or unicycle robots tracking the target law (default points)",
    )
    parser.add_argument(
        "--target-noise-gain",
        type=float,
        default=None,
        help="robot targets' noise gain (default shepherd.yaml's, calibrated at k = 1; a Burger's k = 11: 1.23)",
    )
    parser.add_argument(
        "--target-guard",
        choices=("auto", "none", "barrier"),
        default=None,
        help="robot targets' collision guard (default shepherd.yaml's, auto: barrier for unicycle_robots with bodies)",
    )
    parser.add_argument(
        "--target-guard-margin", type=float, default=None, help="robot targets' guard margin, a.u. (default 0.25)"
    )
    parser.add_argument(
        "--target-guard-herders",
        type=float,
        default=None,
        help="robot targets' responsibility toward herders, 0..1 (default 0.5; 0: no herder rows)",
    )
    parser.add_argument(
        "--loop-delay-s",
        type=float,
        default=None,
        help="a lab's loop delay, lab s: caps both guards' gains at k / (e tau) (default 0: none; scripts/twin's)",
    )


def add_guard_args(parser: argparse.ArgumentParser) -> None:
    """--collision-guard: herding.yaml's collision_guard (auto: barrier with bodies, else none)."""
    parser.add_argument(
        "--collision-guard",
        choices=registry.guard_names(),
        default=None,
        help="the herders' collision guard (default: config/herding.yaml's, auto: barrier where the bodies have radii)",
    )


def lab_overrides(args: argparse.Namespace) -> dict[str, Any]:
    """The lab keys of shepherd.yaml the command line sets (:func:`add_lab_args`)."""
    return {k: getattr(args, k) for k in LAB_FLAGS if getattr(args, k, None) is not None}


def tracking_overrides(args: argparse.Namespace) -> tuple[tuple[str, Any], ...]:
    """The tracking flags given on the command line, as EvalConfig.tracking pairs."""
    return tuple((k, getattr(args, k)) for k in TRACKING_FLAGS if getattr(args, k) is not None)


def controllers_of(choice: str) -> tuple[str, ...]:
    """The controllers of a ``--controller`` choice: every registered one for "both"."""
    return registry.controller_names() if choice == "both" else (choice,)
