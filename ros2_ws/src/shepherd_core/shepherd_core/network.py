"""The driving policy's network, defined once (ROS- and torch-free).

The trainer builds its actor and critic from an :class:`Architecture` (``learn/ppo.py``), the
export records it in the sidecar (its ``ppo`` section), and the loader checks the inference
kernel's layers against it (``controllers/policy.py``). The paper's network (Table II): 5
hidden ReLU layers of 64 units; the input stage is a fixed map of the observation S = [H, T, P]
(K, 6): the obstacle frame (9 features, the committed model's) or a linear map (6 features).
``frame_heading`` (unicycle herders) is the obstacle frame of S plus the herder's driving
direction: its observation is [H, T, P, cos, sin] (K, 8), 11 features.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Mapping

FEATURES: dict[str, int] = {"frame": 9, "relative": 6, "scaled": 6, "frame_heading": 11}
"""Input stages and the number of features each gives the first layer (see learn/networks.py)."""
HEADING_FEATURES = ("frame_heading",)
"""Input stages whose observation carries the herder's driving direction (K, 8) instead of S (K, 6)."""


@dataclass(frozen=True)
class Architecture:
    """``hidden_layers`` ReLU layers of ``hidden_units`` on the ``features`` input stage."""

    features: str = "frame"
    hidden_layers: int = 5
    hidden_units: int = 64

    def __post_init__(self) -> None:
        if self.features not in FEATURES:
            raise ValueError(f"unknown observation features {self.features!r} (use {', '.join(FEATURES)})")

    @property
    def heading(self) -> bool:
        """Whether the observation carries the driving direction (:data:`HEADING_FEATURES`)."""
        return self.features in HEADING_FEATURES

    @property
    def inputs(self) -> int:
        """Columns of the raw observation: 8 with the driving direction, else 6."""
        return 8 if self.heading else 6

    def widths(self, outputs: int) -> tuple[int, ...]:
        """Layer widths from the features to ``outputs`` (2: the action; 1: the critic's value)."""
        return (FEATURES[self.features], *([self.hidden_units] * self.hidden_layers), outputs)

    def describe(self) -> str:
        """E.g. 'frame 9-64-64-64-64-64-2' (the actor)."""
        return f"{self.features} " + "-".join(str(w) for w in self.widths(2))

    @classmethod
    def of(cls, ppo: Mapping[str, Any]) -> "Architecture":
        """The architecture named by a PPO config mapping (a sidecar's ``ppo`` section)."""
        return cls(str(ppo["obs_features"]), int(ppo["hidden_layers"]), int(ppo["hidden_units"]))


PAPER = Architecture()
"""The paper's 5 x 64 network on the obstacle-frame features: the committed model's."""
