"""Simulation parameters: one YAML file, loaded and validated once.

The default file is ``shepherd_sim/config/shepherd.yaml`` (installed with the package and
linked from the repository's ``config/``). Every key is a field of :class:`Params`; the
loader rejects unknown keys, missing keys, wrong types and out-of-range values with a
:class:`ParamsError` whose message is one line naming the key.
"""
from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Mapping

import yaml

DEFAULT_PARAMS_FILE = Path(__file__).resolve().parent / "config" / "shepherd.yaml"


class ParamsError(ValueError):
    """A parameter file or override is malformed; the message is one line naming the key."""


@dataclass(frozen=True)
class Params:
    """Physical, scenario and reward parameters (lengths in a.u., times in s)."""

    goal_radius: float
    domain_radius: float
    obstacle_length: float
    obstacle_width: float
    beta: float
    diffusion: float
    interaction_radius: float
    obstacle_activation: float
    herder_speed: float
    target_speed: float
    dt: float
    chi_star: float
    obstacle_gain: float
    corner_radius: float
    min_surface_distance: float
    goal_clearance: float
    layout_max_tries: int
    p_obs: float
    cone_scale: float
    episode_steps_1h1t: int
    episode_steps_multi: int
    k_a: float
    k_s: float
    k_c: float
    effort_scale: float

    @property
    def obstacle_spacing(self) -> float:
        """Minimum centre-to-centre obstacle distance, sqrt((S+2d*)^2 + (L+2d*)^2) (eq. 1)."""
        d = self.obstacle_activation
        return math.hypot(self.obstacle_width + 2 * d, self.obstacle_length + 2 * d)

    def replace(self, **changes: Any) -> "Params":
        """A validated copy with some fields changed."""
        merged = dataclasses.asdict(self)
        for key, value in changes.items():
            if key not in merged:
                raise ParamsError(f"unknown parameter '{key}'")
            merged[key] = value
        return params_from_mapping(merged)

    def as_dict(self) -> dict[str, Any]:
        return dataclasses.asdict(self)


# Allowed range per key: (low, high, low_inclusive). Every key must be listed.
_RANGES: dict[str, tuple[float, float, bool]] = {
    "goal_radius": (0.0, math.inf, False),
    "domain_radius": (0.0, math.inf, False),
    "obstacle_length": (0.0, math.inf, False),
    "obstacle_width": (0.0, math.inf, False),
    "beta": (0.0, math.inf, True),
    "diffusion": (0.0, math.inf, True),
    "interaction_radius": (0.0, math.inf, False),
    "obstacle_activation": (0.0, math.inf, False),
    "herder_speed": (0.0, math.inf, False),
    "target_speed": (0.0, math.inf, False),
    "dt": (0.0, 1.0, False),
    "chi_star": (0.0, 1.0, False),
    "obstacle_gain": (0.0, math.inf, True),
    "corner_radius": (0.0, math.inf, True),
    "min_surface_distance": (0.0, math.inf, False),
    "goal_clearance": (0.0, math.inf, True),
    "layout_max_tries": (1, 10_000_000, True),
    "p_obs": (0.0, 1.0, True),
    "cone_scale": (0.0, 10.0, False),
    "episode_steps_1h1t": (1, 100_000_000, True),
    "episode_steps_multi": (1, 100_000_000, True),
    "k_a": (0.0, math.inf, True),
    "k_s": (0.0, math.inf, True),
    "k_c": (0.0, math.inf, True),
    "effort_scale": (0.0, math.inf, False),
}


def _check_value(key: str, value: Any, kind: type) -> float | int:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ParamsError(f"parameter '{key}' must be a number, got {type(value).__name__} {value!r}")
    if kind is int and not float(value).is_integer():
        raise ParamsError(f"parameter '{key}' must be an integer, got {value!r}")
    if not math.isfinite(value):
        raise ParamsError(f"parameter '{key}' must be finite, got {value!r}")
    low, high, low_inclusive = _RANGES[key]
    if value < low or (value == low and not low_inclusive) or value > high:
        bracket = "[" if low_inclusive else "("
        raise ParamsError(f"parameter '{key}' = {value!r} is out of range {bracket}{low}, {high}]")
    return kind(value)


def params_from_mapping(raw: Mapping[str, Any]) -> Params:
    """Validate a mapping of every parameter and build :class:`Params`."""
    if not isinstance(raw, Mapping):
        raise ParamsError(f"parameter file must hold a mapping of key: value, got {type(raw).__name__}")
    fields = {f.name: f for f in dataclasses.fields(Params)}
    for key in raw:
        if key not in fields:
            raise ParamsError(f"unknown parameter '{key}'")
    missing = [k for k in fields if k not in raw]
    if missing:
        raise ParamsError(f"missing parameter '{missing[0]}'")
    values = {k: _check_value(k, raw[k], int if fields[k].type in ("int", int) else float) for k in fields}
    p = Params(**values)
    if p.corner_radius > 0.5 * min(p.obstacle_length, p.obstacle_width):
        raise ParamsError(
            f"parameter 'corner_radius' = {p.corner_radius} exceeds half the obstacle width {0.5 * p.obstacle_width}"
        )
    if p.goal_radius >= p.domain_radius:
        raise ParamsError(f"parameter 'goal_radius' = {p.goal_radius} must be below domain_radius {p.domain_radius}")
    return p


def load_params(path: str | Path | None = None, **overrides: Any) -> Params:
    """Load and validate a parameter file (default: the packaged ``shepherd.yaml``).

    ``overrides`` replace single keys after loading and are validated the same way.
    """
    path = Path(path) if path is not None else DEFAULT_PARAMS_FILE
    try:
        text = path.read_text()
    except OSError as exc:
        raise ParamsError(f"cannot read parameter file {path}: {exc.strerror}") from None
    try:
        raw = yaml.safe_load(text)
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        where = f" at line {mark.line + 1}" if mark is not None else ""
        raise ParamsError(f"parameter file {path} is not valid YAML{where}") from None
    if raw is None:
        raise ParamsError(f"parameter file {path} is empty")
    if isinstance(raw, Mapping):
        raw = {**raw, **overrides}
    try:
        return params_from_mapping(raw)
    except ParamsError as exc:
        raise ParamsError(f"{path}: {exc}") from None
