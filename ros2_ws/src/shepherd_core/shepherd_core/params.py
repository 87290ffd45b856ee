"""Physics, training and herding settings: three YAML files, loaded and validated by one loader.

``config/shepherd.yaml`` holds the physical and scenario parameters (:class:`Params`), the
only file the world node, the herder node and the evaluator read. ``config/training.yaml``
holds the reward gains, the curriculum and the 1H-1T episode limit (:class:`TrainingConfig`),
read by the driving env, the PPO trainer, the export and the 1H-1T validation.
``config/herding.yaml`` holds the herders' idle rule (:class:`HerdingConfig`), read by the herder
node and the evaluator. ``config/unicycle.yaml`` holds how a unicycle herder converts its
holonomic command into (v, omega) (:class:`TrackingConfig`), read by the herder side where
``herder_model`` is ``unicycle``. All live in
``shepherd_core/config/`` (installed with the package, linked from the repository's
``config/``). Every key is a field of its dataclass; the loader rejects unknown keys,
missing keys, wrong types and out-of-range values with a :class:`ParamsError` whose message
is one line naming the key.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any, ClassVar, Mapping, TypeVar

import yaml

from shepherd_core.time_scale import to_policy_speed

CONFIG_DIR = Path(__file__).resolve().parent / "config"
DEFAULT_PARAMS_FILE = CONFIG_DIR / "shepherd.yaml"
DEFAULT_TRAINING_FILE = CONFIG_DIR / "training.yaml"
DEFAULT_HERDING_FILE = CONFIG_DIR / "herding.yaml"
DEFAULT_TRACKING_FILE = CONFIG_DIR / "unicycle.yaml"

Range = tuple[float, float, bool]
"""Allowed values of one key: (low, high, low_inclusive); high is always inclusive."""

C = TypeVar("C", bound="_Validated")


class ParamsError(ValueError):
    """A parameter file or override is malformed; the message is one line naming the key."""


class _Validated:
    """What both settings dataclasses share: validated construction from a mapping, replace, as_dict.

    A subclass is a frozen dataclass with a ``RANGES`` entry for every field and may add
    cross-field rules in :meth:`_check`. A field with a default may be absent from a file: a key
    added after files (and the records of runs) were written, absent meaning what they did.
    """

    RANGES: ClassVar[dict[str, Range]]
    CHOICES: ClassVar[dict[str, tuple[str, ...]]] = {}

    @classmethod
    def from_mapping(cls: type[C], raw: Mapping[str, Any]) -> C:
        """Validate a mapping of every field and build the dataclass."""
        if not isinstance(raw, Mapping):
            raise ParamsError(f"parameter file must hold a mapping of key: value, got {type(raw).__name__}")
        fields = {f.name: f for f in dataclasses.fields(cls)}
        for key in raw:
            if key not in fields:
                raise ParamsError(f"unknown parameter '{key}'{_elsewhere(key, cls)}")
        # a field with a default is a key added after files were written: absent means that default
        raw = {**{k: f.default for k, f in fields.items() if f.default is not dataclasses.MISSING}, **raw}
        missing = [k for k in fields if k not in raw]
        if missing:
            raise ParamsError(f"missing parameter '{missing[0]}'")
        values = {
            k: _check_choice(k, raw[k], cls.CHOICES[k])
            if k in cls.CHOICES
            else _check_bool(k, raw[k])
            if fields[k].type in ("bool", bool)
            else _check_value(k, raw[k], int if fields[k].type in ("int", int) else float, cls.RANGES[k])
            for k in fields
        }
        config = cls(**values)
        config._check()
        return config

    def _check(self) -> None:
        """Cross-field rules (none by default); raise :class:`ParamsError` naming the key."""

    def replace(self: C, **changes: Any) -> C:
        """A validated copy with some fields changed."""
        merged = dataclasses.asdict(self)
        for key, value in changes.items():
            if key not in merged:
                raise ParamsError(f"unknown parameter '{key}'{_elsewhere(key, type(self))}")
            merged[key] = value
        return type(self).from_mapping(merged)

    def as_dict(self) -> dict[str, Any]:
        return dataclasses.asdict(self)


@dataclass(frozen=True)
class Params(_Validated):
    """Physical and scenario parameters (lengths in a.u., times in s): ``shepherd.yaml``."""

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
    episode_steps_multi: int
    herder_model: str
    omega_max: float
    unicycle_speed: float
    arena_half_width: float
    time_scale: float = 1.0
    herder_radius: float = 0.0
    target_radius: float = 0.0
    contact_gain: float = 50.0
    contact_margin: float = 0.25
    target_model: str = "points"
    target_command_rate: float = 10.0
    target_noise_gain: float = 1.0
    target_guard: str = "auto"
    target_guard_margin: float = 0.25
    target_guard_gain: float = 50.0
    target_guard_range: float = 3.0
    target_guard_herders: float = 0.5
    loop_delay_s: float = 0.0

    @property
    def obstacle_spacing(self) -> float:
        """Minimum centre-to-centre obstacle distance, sqrt((S+2d*)^2 + (L+2d*)^2) (eq. 1)."""
        d = self.obstacle_activation
        return math.hypot(self.obstacle_width + 2 * d, self.obstacle_length + 2 * d)

    RANGES = {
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
        "episode_steps_multi": (1, 100_000_000, True),
        "omega_max": (0.0, math.inf, False),
        "unicycle_speed": (0.0, math.inf, True),
        "arena_half_width": (0.0, math.inf, True),
        "time_scale": (1.0, math.inf, True),
        "herder_radius": (0.0, math.inf, True),
        "target_radius": (0.0, math.inf, True),
        "contact_gain": (0.0, math.inf, True),
        "contact_margin": (0.0, math.inf, True),
        "target_command_rate": (0.0, math.inf, False),
        "target_noise_gain": (0.0, math.inf, True),
        "target_guard_margin": (0.0, math.inf, True),
        "target_guard_gain": (0.0, 100.0, False),
        "target_guard_range": (0.0, math.inf, False),
        "target_guard_herders": (0.0, 1.0, True),
        "loop_delay_s": (0.0, math.inf, True),
    }
    CHOICES = {
        "herder_model": ("holonomic", "unicycle"),
        "target_model": ("points", "unicycle_robots"),
        "target_guard": ("auto", "none", "barrier"),
    }

    @property
    def unicycle(self) -> bool:
        """Whether herders are unicycles (x, y, theta) driven by (v, omega), not holonomic points."""
        return self.herder_model == "unicycle"

    @property
    def policy_omega_max(self) -> float:
        """omega_max in the policy's time, rad/s: ``omega_max`` (lab seconds) x ``time_scale``
        (:func:`shepherd_core.time_scale.to_policy_speed`); equal to omega_max at k = 1."""
        return to_policy_speed(self.omega_max, self.time_scale)

    @property
    def delay_gain_cap(self) -> float:
        """The largest barrier gain (1/s of the policy's time) for the lab's loop delay tau =
        ``loop_delay_s`` lab s: k / (e tau), where the delayed certificate dh/dt = -gamma h(t - tau)
        still approaches its boundary without crossing it (gamma tau <= 1/e); inf for tau = 0."""
        if self.loop_delay_s <= 0.0:
            return math.inf
        return self.time_scale / (math.e * self.loop_delay_s)

    @property
    def bodies(self) -> bool:
        """Whether herders or targets have bodies (a radius > 0)."""
        return self.herder_radius > 0 or self.target_radius > 0

    @property
    def robot_targets(self) -> bool:
        """Whether targets are unicycle robots (``target_model: unicycle_robots``), not points."""
        return self.target_model == "unicycle_robots"

    @property
    def target_guarded(self) -> bool:
        """Whether robot targets' drivers run the barrier guard (kernels.robots): ``target_guard``
        resolved (``auto``: barrier for ``unicycle_robots`` with bodies); never for point targets."""
        if not self.robot_targets or self.target_guard == "none":
            return False
        return self.target_guard == "barrier" or self.bodies

    @property
    def unicycle_v_max(self) -> float:
        """v_max of a unicycle herder, a.u./s: ``unicycle_speed``, or v_H where that is 0."""
        return self.unicycle_speed if self.unicycle_speed > 0 else self.herder_speed

    def _check(self) -> None:
        if self.corner_radius > 0.5 * min(self.obstacle_length, self.obstacle_width):
            raise ParamsError(
                f"parameter 'corner_radius' = {self.corner_radius} exceeds half the obstacle "
                f"width {0.5 * self.obstacle_width}"
            )
        if self.goal_radius >= self.domain_radius:
            raise ParamsError(
                f"parameter 'goal_radius' = {self.goal_radius} must be below domain_radius {self.domain_radius}"
            )
        if 0 < self.arena_half_width < self.domain_radius:
            raise ParamsError(
                f"parameter 'arena_half_width' = {self.arena_half_width} must be 0 (no walls) or at least "
                f"domain_radius {self.domain_radius} (the agents start in the disc of that radius)"
            )


@dataclass(frozen=True)
class TrainingConfig(_Validated):
    """Reward gains, curriculum and 1H-1T episode limit of the driving task: ``training.yaml``.

    p_obs: probability that a 1H-1T episode starts with the target in the cone Omega_0*;
    cone_scale: the cone's half-angle in units of the obstacle's angular half-width;
    episode_steps_1h1t: 1H-1T step limit (training and validation); k_a, k_s, k_c: reward
    gains of eq. 9; effort_scale: the effort term is k_c |u| / effort_scale (a.u./s);
    p_face: probability that an episode with the target in the cone starts with the herder at
    the obstacle's goal-side face (scenario.sample_face_start); polish_p_obs, polish_p_face: p_obs
    and p_face of the trainer's low-noise polish phase; targets: targets per episode (1: the paper's
    1H-1T task; more: the herder drives the farthest of them outside the goal, the paper's selection
    with one herder, the others drawn within cluster_radius a.u. of the first); fleet_herders: > 0
    trains in the N-herder task instead (:class:`~shepherd_core.fleet_env.FleetBatch`: fleet_herders
    herders, fleet_targets targets, fleet_obstacles obstacles, episodes of at most
    episode_steps_fleet steps; the curriculum and targets keys are then unused); 0: the driving task;
    fleet_reward: eq. 9's goal term on the herder's own target (``own``) or the mean over the
    episode's targets (``team``).
    """

    p_obs: float
    cone_scale: float
    episode_steps_1h1t: int
    k_a: float
    k_s: float
    k_c: float
    effort_scale: float
    p_face: float
    polish_p_obs: float
    polish_p_face: float
    targets: int = 1
    cluster_radius: float = 8.0
    fleet_herders: int = 0
    fleet_targets: int = 100
    fleet_obstacles: int = 3
    episode_steps_fleet: int = 12000
    fleet_reward: str = "own"

    CHOICES = {"fleet_reward": ("own", "team")}
    RANGES = {
        "p_obs": (0.0, 1.0, True),
        "p_face": (0.0, 1.0, True),
        "polish_p_obs": (0.0, 1.0, True),
        "polish_p_face": (0.0, 1.0, True),
        "cone_scale": (0.0, 10.0, False),
        "episode_steps_1h1t": (1, 100_000_000, True),
        "k_a": (0.0, math.inf, True),
        "k_s": (0.0, math.inf, True),
        "k_c": (0.0, math.inf, True),
        "effort_scale": (0.0, math.inf, False),
        "targets": (1, 1000, True),
        "cluster_radius": (0.0, math.inf, False),
        "fleet_herders": (0, 1000, True),
        "fleet_targets": (1, 100_000, True),
        "fleet_obstacles": (0, 100, True),
        "episode_steps_fleet": (1, 100_000_000, True),
    }


@dataclass(frozen=True)
class TrackingConfig(_Validated):
    """How a unicycle herder turns its holonomic command into (v, omega): ``unicycle.yaml``.

    Read by the herder side (evaluator, herder node) only where ``Params.herder_model`` is
    ``unicycle``; the law itself is :func:`shepherd_core.unicycle.track`. law: ``point_offset``
    (track the point ``offset`` a.u. ahead of the axle: v = u.e, omega = u.n / offset) or
    ``heading`` (omega = heading_gain * heading error, v = |u| cos(error)); reverse: drive
    backwards when the command points behind the axle, so the robot never turns more than 90 deg;
    reverse_hysteresis: in [0, 0.99], with reverse the driving direction flips only when the
    command points clearly the other way (u . e beyond -hysteresis |u| going backwards, beyond
    +hysteresis |u| going forwards; 0: at 90 deg, stateless); slow_on_turn: where a limit would
    clip v or omega, scale both by one factor (the commanded curvature is kept, the robot slows
    down to turn); heading_gain: 1/s, the ``heading`` law's gain; observe:
    the position the policy and the selection see, ``axle`` (the robot's centre) or ``offset``
    (the tracked point); command_limit: how the driving policy's output is limited to v_H, ``box``
    (each axis, the paper's) or ``disc`` (its norm, keeping its direction).
    """

    law: str
    offset: float
    reverse: bool
    reverse_hysteresis: float
    slow_on_turn: bool
    heading_gain: float
    observe: str
    command_limit: str

    RANGES = {
        "offset": (0.0, math.inf, False),
        "heading_gain": (0.0, math.inf, False),
        "reverse_hysteresis": (0.0, 0.99, True),
    }
    CHOICES = {"law": ("point_offset", "heading"), "observe": ("axle", "offset"), "command_limit": ("box", "disc")}


@dataclass(frozen=True)
class HerdingConfig:
    """The herders' decision rule beyond the paper's selection: ``herding.yaml``.

    idle_behavior: what a herder without an admissible target does, one of the idle rules of
    :mod:`shepherd_core.registry` (``search``, the default, ``follow``, ``contain``, ``press`` or
    ``goal_rim``, the paper's);
    ``settings``: the other keys, each a setting that some registered rule declares (with its
    range), read as attributes (``herding.follow_standoff``). The file must hold every setting of
    the selected rule. follow_standoff: distance in a.u. behind the followed target (each herder
    adds its own 0..25% and a bearing within +-45 deg); sweep_period: s, period of the sweep's
    breathing radius (used only with a sensing radius).
    collision_guard: the safety layer on every herder's command, ``auto`` (``barrier`` where
    ``Params.bodies``, else ``none``) or a guard of :mod:`shepherd_core.registry`; its settings
    (``guard_margin``, ...) are in ``settings`` too, each with its registered default where the file
    lacks it.
    """

    idle_behavior: str
    settings: tuple[tuple[str, float], ...] = ()
    collision_guard: str = "auto"

    @classmethod
    def from_mapping(cls, raw: Mapping[str, Any]) -> "HerdingConfig":
        """Validate the mapping against the registered idle rules and guards and build the config."""
        from shepherd_core import registry  # the rule table (names and settings; imports nothing heavy)

        if not isinstance(raw, Mapping):
            raise ParamsError(f"parameter file must hold a mapping of key: value, got {type(raw).__name__}")
        declared = {key: spec.settings[key] for spec in registry.IDLE_RULES.values() for key in spec.settings}
        guard_keys = registry.guard_settings()
        for key in raw:
            if key not in ("idle_behavior", "collision_guard") and key not in declared and key not in guard_keys:
                raise ParamsError(f"unknown parameter '{key}'{_elsewhere(key, cls)}")
        if "idle_behavior" not in raw:
            raise ParamsError("missing parameter 'idle_behavior'")
        rule = registry.IDLE_RULES.get(raw["idle_behavior"]) if isinstance(raw["idle_behavior"], str) else None
        if rule is None:
            raise ParamsError(
                "parameter 'idle_behavior' must be one of "
                f"{', '.join(registry.IDLE_RULES)}, got {raw['idle_behavior']!r}"
            )
        for key in rule.settings:
            if key not in raw:
                raise ParamsError(f"missing parameter '{key}' (idle rule {rule.name})")
        guard = _check_choice("collision_guard", raw.get("collision_guard", "auto"), registry.guard_names())
        settings = tuple((key, _check_value(key, raw[key], float, declared[key])) for key in raw if key in declared)
        # the guard settings: the file's where given, else the registered defaults (files older than the guard)
        guard_settings = tuple(
            (key, _check_value(key, raw.get(key, default), float, allowed))
            for key, (allowed, default) in guard_keys.items()
        )
        return cls(rule.name, settings + guard_settings, guard)

    def __getattr__(self, name: str) -> float:
        for key, value in object.__getattribute__(self, "settings"):
            if key == name:
                return value
        raise AttributeError(f"herding settings have no {name!r}")

    def replace(self, **changes: Any) -> "HerdingConfig":
        """A validated copy with some keys changed."""
        return HerdingConfig.from_mapping({**self.as_dict(), **changes})

    def as_dict(self) -> dict[str, Any]:
        """{"idle_behavior": ..., setting: value, ..., "collision_guard": ...}: the file's keys."""
        return {"idle_behavior": self.idle_behavior, **dict(self.settings), "collision_guard": self.collision_guard}


_FILES: dict[type, str] = {
    Params: DEFAULT_PARAMS_FILE.name,
    TrainingConfig: DEFAULT_TRAINING_FILE.name,
    HerdingConfig: DEFAULT_HERDING_FILE.name,
    TrackingConfig: DEFAULT_TRACKING_FILE.name,
}


def _keys(cls: type) -> set[str]:
    """The keys of one settings file: its dataclass fields (herding: the idle rules' settings too)."""
    if cls is HerdingConfig:
        from shepherd_core import registry

        return {
            "idle_behavior",
            "collision_guard",
            *(key for spec in registry.IDLE_RULES.values() for key in spec.settings),
            *registry.guard_settings(),
        }
    return {f.name for f in dataclasses.fields(cls)}


def _elsewhere(key: str, cls: type) -> str:
    """A hint when ``key`` belongs to the other file (e.g. a reward gain in shepherd.yaml)."""
    for other, name in _FILES.items():
        if other is not cls and key in _keys(other):
            return f" (it is a setting of {name})"
    return ""


def _check_choice(key: str, value: Any, choices: tuple[str, ...]) -> str:
    if not isinstance(value, str) or value not in choices:
        raise ParamsError(f"parameter '{key}' must be one of {', '.join(choices)}, got {value!r}")
    return value


def _check_bool(key: str, value: Any) -> bool:
    if not isinstance(value, bool):
        raise ParamsError(f"parameter '{key}' must be true or false, got {type(value).__name__} {value!r}")
    return value


def _check_value(key: str, value: Any, kind: type, allowed: Range) -> float | int:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ParamsError(f"parameter '{key}' must be a number, got {type(value).__name__} {value!r}")
    if kind is int and not float(value).is_integer():
        raise ParamsError(f"parameter '{key}' must be an integer, got {value!r}")
    if not math.isfinite(value):
        raise ParamsError(f"parameter '{key}' must be finite, got {value!r}")
    low, high, low_inclusive = allowed
    if value < low or (value == low and not low_inclusive) or value > high:
        bracket = "[" if low_inclusive else "("
        raise ParamsError(f"parameter '{key}' = {value!r} is out of range {bracket}{low}, {high}]")
    return kind(value)


def read_yaml(path: Path, error: type[Exception] = ValueError, what: str = "parameter file") -> Any:
    """The parsed YAML of ``path``; ``error`` with one line naming ``what`` and the path (and the
    line of a syntax error) when it cannot be read or parsed."""
    try:
        text = path.read_text()
    except OSError as exc:
        raise error(f"cannot read {what} {path}: {exc.strerror}") from None
    try:
        return yaml.safe_load(text)
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        where = f" at line {mark.line + 1}" if mark is not None else ""
        raise error(f"{what} {path} is not valid YAML{where}") from None


def _load(cls: type[C], path: Path, overrides: Mapping[str, Any]) -> C:
    """Read, parse and validate one settings file; ``overrides`` replace single keys first."""
    raw = read_yaml(path, ParamsError)
    if raw is None:
        raise ParamsError(f"parameter file {path} is empty")
    if isinstance(raw, Mapping):
        raw = {**raw, **overrides}
    try:
        return cls.from_mapping(raw)
    except ParamsError as exc:
        raise ParamsError(f"{path}: {exc}") from None


def load_params(path: str | Path | None = None, **overrides: Any) -> Params:
    """Load and validate the physics file (default: the packaged ``shepherd.yaml``).

    ``overrides`` replace single keys after loading and are validated the same way.
    """
    return _load(Params, Path(path) if path is not None else DEFAULT_PARAMS_FILE, overrides)


def write_params(params: Params, path: str | Path) -> Path:
    """Write ``params`` as a physics file that :func:`load_params` reads back to the same values (the
    copy every process of a run reads when the command line overrides keys); returns the path."""
    path = Path(path)
    path.write_text(yaml.safe_dump(params.as_dict(), sort_keys=False))
    return path


def load_training(path: str | Path | None = None, **overrides: Any) -> TrainingConfig:
    """Load and validate the training file (default: the packaged ``training.yaml``); overrides as in
    :func:`load_params`."""
    return _load(TrainingConfig, Path(path) if path is not None else DEFAULT_TRAINING_FILE, overrides)


def load_herding(path: str | Path | None = None, **overrides: Any) -> HerdingConfig:
    """Load and validate the herding file (default: the packaged ``herding.yaml``); overrides as in
    :func:`load_params`."""
    return _load(HerdingConfig, Path(path) if path is not None else DEFAULT_HERDING_FILE, overrides)


def load_tracking(path: str | Path | None = None, **overrides: Any) -> TrackingConfig:
    """Load and validate the unicycle tracking-law file (default: the packaged ``unicycle.yaml``);
    overrides as in :func:`load_params`."""
    return _load(TrackingConfig, Path(path) if path is not None else DEFAULT_TRACKING_FILE, overrides)
