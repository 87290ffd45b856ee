"""The core's extension points: the driving controllers, the idle rules and the collision guards, by name.

Every CLI and node reads these tables (the evaluator, the herder node, the launcher, the
agreement check, the studies, the stall diagnostic, the herding settings' validation), so a new
controller or idle rule is one new module plus one ``register_*`` line below. The entries name
their implementation as ``"module:function"`` and are imported on first use: reading the names
costs no torch or numba import.

A controller factory is called as ``factory(params, model_path)`` and returns a
:data:`~shepherd_core.selection.Controller` ((K, 6) observations -> (K, 2) commands, a.u./s) and
a record of what it loaded (None, or a dict for the results files). An idle rule's ``apply`` is
called as ``apply(commands, herders, targets, idle, times, params, herding, sensing_radius[, memory])``
and overwrites, in place, the commands (B, N, 2) of the herders marked in ``idle`` (B, N);
``apply`` None keeps the goal-rim command every herder gets from the observation kernel.

A rule with per-herder state that lives across steps (``search``'s coverage maps) names a
``memory`` factory, called once per episode batch as ``factory((B, N), params, herding,
sensing_radius)``; it returns None (no state needed) or an object with
``see(herders, seeing, times)``, which the caller runs every step on the herders that observe
(:func:`shepherd_core.selection.apply_idle_rule`) before ``apply`` reads it. Each row (b, j) of
it belongs to herder j of episode b alone; ``apply`` gets it as a ninth argument. Rules without a
factory (or whose factory returned None) are called with the first eight only, as before.

A collision guard (:class:`GuardSpec`; herding.yaml's ``collision_guard``, ``auto`` resolving to
``barrier`` with bodies and ``none`` without) changes the holonomic commands after the controller
and the idle rule, before a unicycle's tracking (:func:`shepherd_core.guard.guard_commands`).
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
    memory: str | None = None


@dataclass(frozen=True)
class GuardSpec:
    """A collision guard: its name, a one-line description, its ``apply`` ("module:function", None:
    the command is left untouched) and ``warm`` functions, and the herding.yaml settings it reads
    with their ranges and defaults (a file without them reads the defaults).

    ``apply`` is called as ``apply(commands, herders, yaw, targets, params, herding, sensing_radius,
    active, guarded, tracking, direction, obstacles)`` and changes, in place, the holonomic commands (B, N, 2)
    a.u./s of the herders marked in ``guarded`` (B, N) (:func:`shepherd_core.guard.guard_commands`)."""

    name: str
    label: str
    apply: str | None
    settings: dict[str, Range]
    defaults: dict[str, float]
    warm: str | None = None


CONTROLLERS: dict[str, ControllerSpec] = {}
IDLE_RULES: dict[str, IdleRuleSpec] = {}
GUARDS: dict[str, GuardSpec] = {}
GUARD_AUTO = "auto"
"""``collision_guard: auto``: ``barrier`` where the bodies have radii (``Params.bodies``), else ``none``."""


def register_controller(spec: ControllerSpec) -> ControllerSpec:
    CONTROLLERS[spec.name] = spec
    return spec


def register_idle_rule(spec: IdleRuleSpec) -> IdleRuleSpec:
    IDLE_RULES[spec.name] = spec
    return spec


def register_guard(spec: GuardSpec) -> GuardSpec:
    GUARDS[spec.name] = spec
    return spec


def guard_names() -> tuple[str, ...]:
    """``auto`` and every registered guard."""
    return (GUARD_AUTO, *GUARDS)


def guard_settings() -> dict[str, tuple[Range, float]]:
    """Every guard setting: its range and default."""
    return {key: (spec.settings[key], spec.defaults[key]) for spec in GUARDS.values() for key in spec.settings}


def resolve_guard(name: str, params: Any) -> str:
    """The guard that ``name`` means under ``params``: ``auto`` -> ``barrier`` with bodies, else ``none``;
    ValueError (one line) naming the choices for an unknown name."""
    if name == GUARD_AUTO:
        return "barrier" if getattr(params, "bodies", False) else "none"
    if name not in GUARDS:
        raise ValueError(f"unknown collision guard {name!r}: choose from {', '.join(guard_names())}")
    return name


def guard_apply(name: str, params: Any) -> Callable[..., None] | None:
    """The ``apply`` function of the guard ``name`` resolves to (None: commands untouched)."""
    ref = GUARDS[resolve_guard(name, params)].apply
    return resolve(ref) if ref else None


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


def make_controller(
    name: str, params: Any, model_path: Any = None, command_limit: str = "box"
) -> tuple[Callable, dict[str, Any] | None]:
    """The controller ``name`` built by its factory, and its record (None for a model-free one).
    ``command_limit``: ``box`` (each axis limited to v_H, the paper's) or ``disc`` (the norm; for
    unicycle herders, :class:`~shepherd_core.params.TrackingConfig`)."""
    controller, record = resolve(controller_spec(name).factory)(params, model_path)
    if getattr(controller, "inputs", 6) == 8 and not getattr(params, "unicycle", False):
        raise ValueError(
            f"controller {name!r} ({model_path}) observes its driving direction: it drives unicycle herders only "
            "(herder_model: unicycle)"
        )
    if command_limit != "box":
        if not hasattr(controller, "with_command_limit"):
            raise ValueError(f"controller {name!r} has no command limit {command_limit!r}: it limits each axis only")
        controller = controller.with_command_limit(command_limit)
    return controller, record


def idle_rule_apply(name: str) -> Callable[..., None] | None:
    """The ``apply`` function of the idle rule ``name`` (None: keep the goal-rim command)."""
    if name not in IDLE_RULES:
        raise ValueError(f"unknown idle rule {name!r}: choose from {', '.join(IDLE_RULES)}")
    ref = IDLE_RULES[name].apply
    return resolve(ref) if ref else None


def idle_memory(herding: Any, shape: tuple[int, int], params: Any, sensing_radius: float | None) -> Any:
    """A fresh memory for (B, N) herders of ``herding``'s idle rule (None: the rule keeps none,
    ``herding`` is None, or the rule needs none under this sensing)."""
    if herding is None:
        return None
    if herding.idle_behavior not in IDLE_RULES:
        raise ValueError(f"unknown idle rule {herding.idle_behavior!r}: choose from {', '.join(IDLE_RULES)}")
    ref = IDLE_RULES[herding.idle_behavior].memory
    return resolve(ref)(shape, params, herding, sensing_radius) if ref else None


def warm_guards() -> list[str]:
    """Compile every registered guard's kernels (their ``warm``); returns the guard names."""
    for spec in GUARDS.values():
        if spec.warm:
            resolve(spec.warm)()
    return list(GUARDS)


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

# Settings a rule shares with the rule it builds on (contain follows far targets; search fences).
_FOLLOW_SETTINGS: dict[str, Range] = {
    "follow_standoff": (0.0, float("inf"), True),
    "sweep_period": (0.0, float("inf"), False),
}
_CONTAIN_SETTINGS: dict[str, Range] = {
    **_FOLLOW_SETTINGS,
    "fence_gap": (0.0, float("inf"), False),
    "contain_radius": (0.0, float("inf"), True),
    "gate_clearance": (0.0, float("inf"), True),
}
register_idle_rule(
    IdleRuleSpec(
        "follow",
        "wait behind the nearest visible target outside the goal; sweep when none is visible",
        "shepherd_core.idle_rules:follow",
        _FOLLOW_SETTINGS,
        warm="shepherd_core.idle_rules:warm_follow",
    )
)
register_idle_rule(IdleRuleSpec("goal_rim", "the paper's rule: go to the goal boundary and wait there", None, {}))
register_idle_rule(
    IdleRuleSpec(
        "contain",
        "follow while targets are far out; else fence just outside the goal rim at an own slot (holds the swarm)",
        "shepherd_core.contain:contain",
        _CONTAIN_SETTINGS,
        warm="shepherd_core.contain:warm_contain",
    )
)
register_idle_rule(
    IdleRuleSpec(
        "press",
        "contain, and push the outermost target of the own cell inside the goal toward the centre (strong noise)",
        "shepherd_core.press:press",
        {
            **_CONTAIN_SETTINGS,
            "press_gap": (0.0, float("inf"), True),
            "press_gain": (0.0, float("inf"), False),
        },
        warm="shepherd_core.press:warm_press",
    )
)
register_idle_rule(
    IdleRuleSpec(
        "search",
        "contain; seeing nothing, visit the cells its own coverage map has not seen for search_stale s, else fence",
        "shepherd_core.search_rule:search",
        {
            **_CONTAIN_SETTINGS,
            "search_stale": (0.0, float("inf"), True),
            "search_cell": (0.0, 1.0, False),
            "search_margin": (0.0, float("inf"), True),
            "search_distance_weight": (0.0, float("inf"), True),
            "search_sector_weight": (0.0, float("inf"), True),
            "search_rim_rate": (1.0, float("inf"), True),
            "search_explore": (0.0, 1.0, True),
            "search_recall": (0.0, 1.0, True),
            "search_outward": (0.0, float("inf"), True),
            "search_box_speed": (0.0, 1.0, True),
        },
        warm="shepherd_core.search_rule:warm_search",
        memory="shepherd_core.search_memory:new_memory",
    )
)

# --- the registered collision guards (herding.yaml's collision_guard; docs in its comments) -----
register_guard(GuardSpec("none", "no guard: the command as the controller or idle rule gives it", None, {}, {}))
register_guard(
    GuardSpec(
        "barrier",
        "barrier certificates for single integrators (Wang, Ames & Egerstedt 2017): one exact 2-D QP per herder",
        "shepherd_core.guard:barrier",
        {
            "guard_margin": (0.0, float("inf"), True),
            "guard_gain": (0.0, 100.0, False),
            "guard_range": (0.0, float("inf"), False),
            "guard_target_drift": (0.0, 1.0, True),
            "guard_target_slack": (0.0, float("inf"), True),
            "guard_observe_bodies": (0.0, float("inf"), True),
        },
        {
            "guard_margin": 0.25,
            "guard_gain": 50.0,
            "guard_range": 3.0,
            "guard_target_drift": 1.0,
            "guard_target_slack": 0.0,
            "guard_observe_bodies": 1.0,
        },
        warm="shepherd_core.guard:warm",
    )
)
