"""The world node's parameters: every physics parameter of shepherd.yaml and the run knobs
(:class:`RunConfig`), declared read-only on the node and validated (:func:`validate_run`)."""

from __future__ import annotations

import dataclasses
import math

from rcl_interfaces.msg import ParameterDescriptor

from shepherd_core.params import Params, load_params
from shepherd_core.scenario import check_scenario_args
from shepherd_sim.ros_common import NodeConfigError, declare
from shepherd_sim.scheduling import MODES


@dataclasses.dataclass
class RunConfig:
    """The world's run knobs (all ROS parameters; times in s of wall time, but hold_s)."""

    num_herders: int = 10
    num_targets: int = 100
    num_obstacles: int = 3
    seed: int = 0
    episodes: int = 1
    mode: str = "lockstep"
    max_steps: int = 0  # declared with default params.episode_steps_multi
    herder_timeout_s: float = 2.0
    startup_timeout_s: float = 60.0
    max_command_age_s: float = 0.05
    status_every: int = 10
    view_every: int = 10
    extra_state_subscribers: int = 0  # wait for these besides the herders (e.g. 1 recorder)
    metrics_path: str = ""
    executor: str = "events"
    hold_s: float = 0.0  # s of the policy's time each episode runs past t_g (shepherd_core.hold); 0: ends at t_g


def validate_run(cfg: RunConfig, params: Params) -> None:
    """Raise ScenarioError on an impossible N, M, C, seed or episode count (the core's one check),
    NodeConfigError on another out-of-range run knob."""
    check_scenario_args(cfg.num_herders, cfg.num_targets, cfg.num_obstacles, params, cfg.seed, cfg.episodes)
    for name in ("max_steps", "status_every", "view_every"):
        if getattr(cfg, name) < 1:
            raise NodeConfigError(f"parameter '{name}' must be >= 1, got {getattr(cfg, name)}")
    if cfg.extra_state_subscribers < 0:
        raise NodeConfigError(f"parameter 'extra_state_subscribers' must be >= 0, got {cfg.extra_state_subscribers}")
    if not (math.isfinite(cfg.hold_s) and cfg.hold_s >= 0):
        raise NodeConfigError(f"parameter 'hold_s' must be a finite number of seconds >= 0, got {cfg.hold_s}")
    for name in ("herder_timeout_s", "startup_timeout_s", "max_command_age_s"):
        v = getattr(cfg, name)
        if not (math.isfinite(v) and v > 0):
            raise NodeConfigError(f"parameter '{name}' must be a positive number of seconds, got {v}")
    if cfg.mode not in MODES:
        raise NodeConfigError(f"parameter 'mode' must be one of {', '.join(MODES)}, got {cfg.mode!r}")


def declare_params(node) -> tuple[Params, RunConfig]:
    """Declare every physics parameter and run knob on ``node``; return them validated.

    All are read-only: the world reads them once at start, so ``ros2 param set`` is refused
    instead of reporting a change that would have no effect.
    """
    params_file = declare(
        node,
        "params_file",
        "",
        "YAML file with the physics/scenario defaults (empty: packaged shepherd.yaml)",
        read_only=True,
    )
    base = load_params(params_file or None)
    physics = {}
    for field in dataclasses.fields(Params):
        # Types are checked by Params.replace (its errors name the key), so no coercion here.
        descriptor = ParameterDescriptor(
            description=f"shepherd.yaml: {field.name}", read_only=True, dynamic_typing=True
        )
        physics[field.name] = node.declare_parameter(field.name, getattr(base, field.name), descriptor).value
    params = base.replace(**physics)
    values = {}
    for field in dataclasses.fields(RunConfig):
        default = params.episode_steps_multi if field.name == "max_steps" else field.default
        values[field.name] = declare(node, field.name, default, f"world run knob {field.name}", read_only=True)
    cfg = RunConfig(**values)
    validate_run(cfg, params)
    return params, cfg
