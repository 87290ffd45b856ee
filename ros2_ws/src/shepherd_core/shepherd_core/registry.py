"""The core's extension points: the driving controllers and the idle rules, by name.

Every CLI and node reads these tables (the evaluator, the herder node, the launcher, the
agreement check, the studies, the stall diagnostic, the herding settings' validation), so a new
controller or idle rule is one new module plus one ``register_*`` line below. The entries name
their implementation as ``"module:function"`` and are imported on first use: reading the names
costs no torch or numba import.

A controller factory is called as ``factory(params, model_path)`` and returns a
:data:`~shepherd_core.selection.Controller` ((K, 6) observations -> (K, 2) commands, a.u./s) and
a record of what it loaded (None, or a dict for the results files). An idle rule's ``apply`` is
called as ``apply(commands, herders, targets, idle, times, params, herding, sensing_radius)``
and overwrites, in place, the commands (B, N, 2) of the herders marked in ``idle`` (B, N);
``apply`` None keeps the goal-rim command every herder gets from the observation kernel.
"""

from __future__ import annotations

import importlib
from dataclasses import dataclass
from functools import lru_cache
from typing import Any, Callable

Range = tuple[float, float, bool]
"""Allowed values of a setting: (low, high, low_inclusive); high is inclusive (as in params)."""


class ControllerError(RuntimeError):
    """A controller could not be built (e.g. a missing or corrupt model file); one-line message."""


@dataclass(frozen=True)
class ControllerSpec:
    """A driving controller: its name, its label in figures and tables, its factory, whether it needs a model file."""

    name: str
    label: str
    factory: str
    needs_model: bool


@dataclass(frozen=True)
class IdleRuleSpec:
    """An idle rule: its name, a one-line description, its ``apply`` and ``warm`` functions
    ("module:function" or None) and the herding.yaml settings it reads with their ranges."""

    name: str
    label: str
    apply: str | None
    settings: dict[str, Range]
    warm: str | None = None


CONTROLLERS: dict[str, ControllerSpec] = {}
IDLE_RULES: dict[str, IdleRuleSpec] = {}


def register_controller(spec: ControllerSpec) -> ControllerSpec:
    CONTROLLERS[spec.name] = spec
    return spec


def register_idle_rule(spec: IdleRuleSpec) -> IdleRuleSpec:
    IDLE_RULES[spec.name] = spec
    return spec


@lru_cache(maxsize=None)
def resolve(ref: str) -> Callable[..., Any]:
    """The function named by ``"module:function"`` (looked up once: the closed loop asks every step)."""
    module, _, name = ref.partition(":")
    return getattr(importlib.import_module(module), name)


def controller_names() -> tuple[str, ...]:
    return tuple(CONTROLLERS)


def idle_rule_names() -> tuple[str, ...]:
    return tuple(IDLE_RULES)


def controller_spec(name: str) -> ControllerSpec:
    """The spec of ``name``; ValueError (one line) naming the choices otherwise."""
    if name not in CONTROLLERS:
        raise ValueError(f"unknown controller {name!r}: choose from {', '.join(CONTROLLERS)}")
    return CONTROLLERS[name]


def make_controller(name: str, params: Any, model_path: Any = None) -> tuple[Callable, dict[str, Any] | None]:
    """The controller ``name`` built by its factory, and its record (None for a model-free one)."""
    return resolve(controller_spec(name).factory)(params, model_path)


def idle_rule_apply(name: str) -> Callable[..., None] | None:
    """The ``apply`` function of the idle rule ``name`` (None: keep the goal-rim command)."""
    if name not in IDLE_RULES:
        raise ValueError(f"unknown idle rule {name!r}: choose from {', '.join(IDLE_RULES)}")
    ref = IDLE_RULES[name].apply
    return resolve(ref) if ref else None


def warm_idle_rules() -> list[str]:
    """Compile every registered idle rule's kernels (their ``warm``); returns the rule names."""
    for spec in IDLE_RULES.values():
        if spec.warm:
            resolve(spec.warm)()
    return list(IDLE_RULES)


# --- the registered controllers and idle rules ------------------------------------------------
register_controller(
    ControllerSpec(
        "policy", "learned policy", "shepherd_core.controllers.policy:controller_from_file", needs_model=True
    )
)
register_controller(
    ControllerSpec("vortex", "vortex heuristic", "shepherd_core.controllers.vortex:controller", needs_model=False)
)

register_idle_rule(
    IdleRuleSpec(
        "follow",
        "wait behind the nearest visible target outside the goal; sweep when none is visible",
        "shepherd_core.idle_rules:follow",
        {"follow_standoff": (0.0, float("inf"), True), "sweep_period": (0.0, float("inf"), False)},
        warm="shepherd_core.idle_rules:warm_follow",
    )
)
register_idle_rule(IdleRuleSpec("goal_rim", "the paper's rule: go to the goal boundary and wait there", None, {}))
register_idle_rule(
    IdleRuleSpec(
        "contain",
        "follow while targets are far out; else fence just outside the goal rim at an own slot (holds the swarm)",
        "shepherd_core.contain:contain",
        {
            "follow_standoff": (0.0, float("inf"), True),
            "sweep_period": (0.0, float("inf"), False),
            "fence_gap": (0.0, float("inf"), False),
            "contain_radius": (0.0, float("inf"), True),
            "gate_clearance": (0.0, float("inf"), True),
        },
        warm="shepherd_core.contain:warm_contain",
    )
)
