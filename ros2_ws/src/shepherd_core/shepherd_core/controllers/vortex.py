"""The vortex heuristic driving controller (the paper's baseline, after its reference [medio]).

It reads the same observation as the learned policy, S = [H, T, P] (K, 6), and returns
u (K, 2) in a.u./s. The obstacle's shape follows from P alone (its long side faces the goal).

Formula, for target T, herder H, closest obstacle centre P:

1. Desired push direction p of the target. Away from the obstacle's shadow it is the goal
   direction g = -T/|T|. With a the unit long axis, o = P/|P| (pointing away from the goal),
   x = (T - P).a and y = (T - P).o, the target is shadowed when y > 0 and |x| < L/2 + m; it
   is then pushed tangentially, parallel to the obstacle, toward the waypoint just past the
   nearer end, W = P + sign(x) (L/2 + m) a:  p = normalize(W - T). From W the straight line
   to the goal clears the obstacle for m >= (L/2) S / (2 |P|).
2. Drive point behind the target: D = T - delta p (fixed standoff delta).
3. Vortex approach around the target. With e = H - T, rho = |e| and alpha the signed angle
   from the drive side (-p) to e: if rho < r_v and |alpha| > alpha_0 the herder circles T,
       u = v_H normalize(-sign(alpha) perp(e/rho) + k_r (r_v - rho) e/rho),
   so it reaches the back without pushing the target the wrong way; otherwise it goes to D,
       u = clip_{v_H}(k_p (D' - H)),
   where D' = D unless the obstacle lies between H and D (|x_H| < L/2 + m and y_H, y_D of
   opposite signs): then D' is the waypoint past the nearer end on D's side,
   P + sign(x_H) (L/2 + m) a + sign(y_D) (S/2 + m/2) o, so the
   herder walks around the obstacle instead of pressing against its flat side.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import Any

import numpy as np

from shepherd_core import portable_math as pm
from shepherd_core.dynamics import limit_command
from shepherd_core.geometry import obstacles_facing_goal
from shepherd_core.params import Params


def _unit(v: np.ndarray) -> np.ndarray:
    n = np.hypot(v[..., 0], v[..., 1])[..., None]
    return np.where(n > 1e-12, v / np.where(n > 1e-12, n, 1.0), 0.0)


def _perp(v: np.ndarray) -> np.ndarray:
    """v rotated by +90 degrees."""
    return np.stack((-v[..., 1], v[..., 0]), axis=-1)


@dataclass
class VortexController:
    """Heuristic herder; gains in a.u. and s (see the module docstring for the formula)."""

    params: Params
    standoff: float = 1.0  # delta: distance behind the target while pushing
    vortex_radius: float = 2.5  # r_v: circling radius (= lambda, so circling does not push)
    vortex_angle: float = np.deg2rad(35.0)  # alpha_0: circle while farther than this from the back
    radial_gain: float = 2.0  # k_r
    position_gain: float = 8.0  # k_p, 1/s
    end_margin: float = 2.0  # m: how far past the obstacle's end the target is routed
    command_limit: str = "box"  # box: each axis clipped to v_H (the paper's); disc: the norm

    def with_command_limit(self, command_limit: str) -> "VortexController":
        return dataclasses.replace(self, command_limit=command_limit)

    def push_direction(self, target: np.ndarray, center: np.ndarray) -> np.ndarray:
        """Unit direction (K, 2) in which the target should move."""
        g = _unit(-target)
        yaw = obstacles_facing_goal(center[:, None, :]).yaw[:, 0]
        axis = np.stack((pm.cos(yaw), pm.sin(yaw)), axis=-1)  # long side
        out = _unit(center)  # from the goal through the obstacle
        rel = target - center
        along, across = (rel * axis).sum(-1), (rel * out).sum(-1)
        half = 0.5 * self.params.obstacle_length + self.end_margin
        shadowed = (across > 0.0) & (np.abs(along) < half)
        side = np.where(along >= 0.0, 1.0, -1.0)
        waypoint = center + (side * half)[:, None] * axis
        return np.where(shadowed[:, None], _unit(waypoint - target), g)

    def _frame(self, point: np.ndarray, center: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Obstacle frame: long axis a (K, 2), and the point's coordinates x along a, y along P/|P|."""
        yaw = obstacles_facing_goal(center[:, None, :]).yaw[:, 0]
        axis = np.stack((pm.cos(yaw), pm.sin(yaw)), axis=-1)
        rel = point - center
        return axis, (rel * axis).sum(-1), (rel * _unit(center)).sum(-1)

    def route(self, herder: np.ndarray, destination: np.ndarray, center: np.ndarray) -> np.ndarray:
        """Where the herder heads (K, 2): the destination, or the nearer obstacle end if the obstacle is in between."""
        axis, x_h, y_h = self._frame(herder, center)
        _, _, y_d = self._frame(destination, center)
        half = 0.5 * self.params.obstacle_length + self.end_margin
        blocked = (np.abs(x_h) < half) & (y_h * y_d < 0.0)
        side = np.where(x_h >= 0.0, 1.0, -1.0)
        # Step past the end onto the destination's side, so the route cannot flip back.
        lateral = np.sign(y_d) * (0.5 * self.params.obstacle_width + 0.5 * self.end_margin)
        waypoint = center + (side * half)[:, None] * axis + lateral[:, None] * _unit(center)
        return np.where(blocked[:, None], waypoint, destination)

    def __call__(self, obs: np.ndarray) -> np.ndarray:
        obs = np.asarray(obs, dtype=float)
        herder, target, center = obs[:, 0:2], obs[:, 2:4], obs[:, 4:6]
        p = self.push_direction(target, center)
        drive_point = self.route(herder, target - self.standoff * p, center)
        e = herder - target
        rho = np.hypot(e[:, 0], e[:, 1])
        e_hat = _unit(e)
        back = -p
        alpha = pm.arctan2(back[:, 0] * e_hat[:, 1] - back[:, 1] * e_hat[:, 0], (back * e_hat).sum(-1))
        circle = (rho < self.vortex_radius) & (np.abs(alpha) > self.vortex_angle)
        # Rotating e toward the back means turning by -sign(alpha).
        swirl = -np.sign(alpha)[:, None] * _perp(e_hat) + self.radial_gain * (self.vortex_radius - rho)[:, None] * e_hat
        u_circle = self.params.herder_speed * _unit(swirl)
        u_drive = self.position_gain * (drive_point - herder)
        u = np.where(circle[:, None], u_circle, u_drive)
        return limit_command(u, self.params.herder_speed, self.command_limit)


def controller(params: Params, model_path: Any = None) -> tuple[VortexController, None]:
    """The registry's factory of the ``vortex`` controller (no model file)."""
    return VortexController(params), None
