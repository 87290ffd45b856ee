"""The lab twin's physics, ROS-free: robots with bodies integrated from their cmd_vel, contacts counted.

Used by :mod:`shepherd_sim.robot_sim`. Every quantity is in the lab's units: metres, seconds of lab
(wall) time, rad. Robots are herders (kind 0) and targets (kind 1), one row each of the arrays:

- ``pos`` (R, 2) m and ``yaw`` (R,) rad: the true poses (what a motion-capture system sees);
- ``vel`` (R, 2): the velocity the base is at, after its acceleration limits: ``omni`` (v_x, v_y) m/s
  in the lab frame; ``unicycle`` (v m/s along the heading, omega rad/s);
- ``cmd`` (R, 2): the velocity it was last commanded (same units; ``omni`` from linear.x, linear.y,
  ``unicycle`` from linear.x, angular.z), clamped to the limits.

Kinematics, per kind (herders' and targets' may differ), with limits per kind (:class:`Limits`):
``omni`` bases (holonomic-limit robots) limit each axis of the velocity to ``v_max`` and each axis of
its change to ``accel_max`` m/s^2, with no turn limit (yaw stays); ``unicycle`` bases limit |v| to
``v_max`` and |omega| to ``omega_max``, the change of v to ``accel_max`` and of omega to
``alpha_max`` rad/s^2, and drive an arc over each substep.

Bodies: discs of radius ``radius`` m per kind; the obstacles are the layout's rounded rectangles
(the core's shape, a.u. converted with the layout's scale). A contact is a substep where a pair's
centre distance is below r_i + r_j (robot-robot) or a robot's centre is closer than its radius to an
obstacle's surface (robot-obstacle), after the robots' unconstrained motion: the twin counts it and
resolves it by removing, from each robot's displacement and velocity, the part along the contact
normal that moves it into the other body (a robot stops against what it touched; it is not pushed
back). Counts per pair kind (:data:`PAIR_KINDS`): substeps with a contact, and the minimum gap
(distance minus the radii, m) over the run, taken before the resolution: a negative gap is how far a
body would have gone into the other.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from shepherd_core.geometry import Obstacles, signed_distance
from shepherd_core.params import Params

KINEMATICS = ("omni", "unicycle")
HERDER, TARGET = 0, 1
PAIR_KINDS = ("herder_herder", "herder_target", "target_target", "herder_obstacle", "target_obstacle")
RESOLVE_PASSES = 3  # passes of the contact resolution per substep (chains of touching robots)
PLACE_PASSES = 20  # passes that separate overlapping bodies at the start
PLACE_CLEARANCE_M = 1e-4  # gap left between bodies separated at the start, m


@dataclasses.dataclass(frozen=True)
class Limits:
    """One kind of robot's base: v_max (m/s; omni: per axis), omega_max (rad/s, unicycle), accel_max
    (m/s^2; omni: per axis), alpha_max (rad/s^2, unicycle), radius (m)."""

    v_max: float
    omega_max: float
    accel_max: float
    alpha_max: float
    radius: float

    def check(self, name: str) -> None:
        """ValueError (one line) naming the field of ``name`` that is not a positive number (radius: >= 0)."""
        for field in dataclasses.fields(self):
            v = getattr(self, field.name)
            ok = math.isfinite(v) and (v >= 0 if field.name == "radius" else v > 0)
            if not ok:
                what = "a number >= 0" if field.name == "radius" else "a positive number"
                raise ValueError(f"{name}_{field.name} must be {what}, got {v}")


class TwinPhysics:
    """Robots of two kinds integrated from their commands (module doc).

    ``kinematics``: one of :data:`KINEMATICS` for every robot, or (herders', targets'); ``pos`` (R, 2) m,
    ``yaw`` (R,) rad: initial poses, herders first (``num_herders`` of them);
    ``obstacle_centers`` (C, 2) / ``obstacle_yaw`` (C,) in the core's a.u. about the goal at
    ``goal_m`` with ``scale`` m per a.u. (``params`` gives their shape).
    """

    def __init__(
        self,
        kinematics: str | tuple[str, str],
        limits: tuple[Limits, Limits],
        pos: np.ndarray,
        yaw: np.ndarray,
        num_herders: int,
        params: Params,
        goal_m: np.ndarray,
        scale: float,
        obstacle_centers: np.ndarray,
        obstacle_yaw: np.ndarray,
    ) -> None:
        kinematics = (kinematics, kinematics) if isinstance(kinematics, str) else tuple(kinematics)
        for k in kinematics:
            if k not in KINEMATICS:
                raise ValueError(f"kinematics must be one of {', '.join(KINEMATICS)}, got {k!r}")
        self.kinematics = kinematics
        self.pos = np.array(pos, dtype=float).reshape(-1, 2)
        self.yaw = np.array(yaw, dtype=float).reshape(-1)
        n = len(self.pos)
        self.kind = np.where(np.arange(n) < num_herders, HERDER, TARGET)
        pick = lambda attr: np.array([getattr(limits[k], attr) for k in self.kind], dtype=float)  # noqa: E731
        self.v_max, self.omega_max = pick("v_max"), pick("omega_max")
        self.accel_max, self.alpha_max, self.radius = pick("accel_max"), pick("alpha_max"), pick("radius")
        self.omni = np.array([kinematics[k] == "omni" for k in self.kind], dtype=bool)
        self.vel = np.zeros((n, 2))
        self.cmd = np.zeros((n, 2))
        self.params, self.goal_m, self.scale = params, np.asarray(goal_m, dtype=float), float(scale)
        self.obstacles = Obstacles(
            np.asarray(obstacle_centers, dtype=float).reshape(1, -1, 2),
            np.asarray(obstacle_yaw, dtype=float).reshape(1, -1),
        )
        self.path = np.zeros(n)  # m driven per robot
        self.contact_steps = dict.fromkeys(PAIR_KINDS, 0)
        self.min_gap = dict.fromkeys(PAIR_KINDS, math.inf)
        self.substeps = 0
        iu = np.triu_indices(n, 1)
        self._pairs = iu
        kinds = self.kind[iu[0]] + self.kind[iu[1]]  # 0 hh, 1 ht, 2 tt
        self._pair_kind = np.array(PAIR_KINDS[:3])[kinds]
        self._reach = self.radius[iu[0]] + self.radius[iu[1]]
        self.start_moved = self._place()

    def command(self, index: int, a: float, b: float) -> bool:
        """Set robot ``index``'s command: omni (v_x, v_y) m/s, unicycle (v m/s, omega rad/s); clamped to
        its limits. Returns True when it was clamped."""
        if self.omni[index]:
            lim = (self.v_max[index], self.v_max[index])
        else:
            lim = (self.v_max[index], self.omega_max[index])
        c = (min(max(a, -lim[0]), lim[0]), min(max(b, -lim[1]), lim[1]))
        self.cmd[index] = c
        return c != (a, b)

    def speed(self) -> np.ndarray:
        """(R,) linear speed of every robot, m/s (omni: the norm of (v_x, v_y); unicycle: |v|)."""
        return np.where(self.omni, np.hypot(self.vel[:, 0], self.vel[:, 1]), np.abs(self.vel[:, 0]))

    def stop(self, index: int) -> None:
        """Command robot ``index`` to zero (a base whose command timed out); it decelerates at its limits."""
        self.cmd[index] = 0.0

    def step(self, dt: float) -> None:
        """Advance every robot by ``dt`` s: velocities toward the commands at the acceleration limits,
        then positions (omni: straight; unicycle: an arc), then contacts counted and resolved."""
        if dt <= 0:
            return
        omni = self.omni[:, None]
        linear = (self.accel_max * dt)[:, None]
        angular = (self.alpha_max * dt)[:, None]
        limit = np.where(omni, linear, np.concatenate((linear, angular), axis=1))
        self.vel += np.clip(self.cmd - self.vel, -limit, limit)
        v, w = self.vel[:, 0], np.where(self.omni, 0.0, self.vel[:, 1])
        turn = w * dt
        small = np.abs(turn) < 1e-9
        safe = np.where(small, 1.0, w)
        c0, s0 = np.cos(self.yaw), np.sin(self.yaw)
        c1, s1 = np.cos(self.yaw + turn), np.sin(self.yaw + turn)
        dx = np.where(small, v * dt * c0, v / safe * (s1 - s0))
        dy = np.where(small, v * dt * s0, -v / safe * (c1 - c0))
        disp = np.where(omni, self.vel * dt, np.stack((dx, dy), axis=-1))
        self.yaw = np.where(self.omni, self.yaw, np.arctan2(s1, c1))
        disp = self._resolve(disp)
        self.pos = self.pos + disp
        self.path += np.hypot(disp[:, 0], disp[:, 1])
        self.substeps += 1

    def _obstacle_distance(self, points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(R, C) signed surface distances (m) of ``points`` (R, 2) m and their outward normals (R, C, 2)."""
        if not self.obstacles.centers.shape[1]:
            return np.zeros((len(points), 0)), np.zeros((len(points), 0, 2))
        au = (points - self.goal_m) / self.scale
        sd, grad = signed_distance(au[None], self.obstacles, self.params)
        return sd[0] * self.scale, grad[0]

    def _place(self) -> np.ndarray:
        """Separate bodies that overlap at the start (the core samples centres, not bodies), as a lab
        places its robots: each out of the obstacle along the surface normal, each overlapping pair
        apart along its centre line, by the overlap plus :data:`PLACE_CLEARANCE_M`. Returns how far
        each robot was moved, (R,) m."""
        start = self.pos.copy()
        i, j = self._pairs
        for _ in range(PLACE_PASSES):
            moved = False
            sd, grad = self._obstacle_distance(self.pos)
            for r, c in zip(*np.nonzero(sd - self.radius[:, None] < 0)):
                self.pos[r] += grad[r, c] * (self.radius[r] - sd[r, c] + PLACE_CLEARANCE_M)
                moved = True
            d = self.pos[i] - self.pos[j]
            dist = np.hypot(d[:, 0], d[:, 1])
            for p in np.flatnonzero(dist < self._reach):
                n = d[p] / dist[p] if dist[p] > 0 else np.array([1.0, 0.0])
                push = 0.5 * (self._reach[p] - dist[p] + PLACE_CLEARANCE_M) * n
                self.pos[i[p]] += push
                self.pos[j[p]] -= push
                moved = True
            if not moved:
                break
        return np.hypot(*(self.pos - start).T)

    def _count(self, pos: np.ndarray) -> list[tuple[int, int, np.ndarray]]:
        """Count this substep's contacts at ``pos`` (R, 2); return them as (i, j or -1, normal from the
        other body to i) for the resolution (j = -1: an obstacle)."""
        found: list[tuple[int, int, np.ndarray]] = []
        i, j = self._pairs
        d = pos[i] - pos[j]
        dist = np.hypot(d[:, 0], d[:, 1])
        gap = dist - self._reach
        seen: set[str] = set()
        for kind in PAIR_KINDS[:3]:
            sel = self._pair_kind == kind
            if sel.any():
                self.min_gap[kind] = min(self.min_gap[kind], float(gap[sel].min()))
        for p in np.flatnonzero(gap < 0):
            seen.add(str(self._pair_kind[p]))
            n = d[p] / dist[p] if dist[p] > 0 else np.array([1.0, 0.0])
            found.append((int(i[p]), int(j[p]), n))
        sd, grad = self._obstacle_distance(pos)
        if sd.size:
            ogap = sd - self.radius[:, None]
            for k, kind in ((HERDER, "herder_obstacle"), (TARGET, "target_obstacle")):
                rows = self.kind == k
                if rows.any():
                    self.min_gap[kind] = min(self.min_gap[kind], float(ogap[rows].min()))
            for r, c in zip(*np.nonzero(ogap < 0)):
                seen.add("herder_obstacle" if self.kind[r] == HERDER else "target_obstacle")
                found.append((int(r), -1, grad[r, c]))
        for kind in seen:
            self.contact_steps[kind] += 1
        return found

    def _resolve(self, disp: np.ndarray) -> np.ndarray:
        """Count the contacts after ``disp`` (R, 2) m and remove each robot's motion into what it touches."""
        contacts = self._count(self.pos + disp)
        for _ in range(RESOLVE_PASSES if contacts else 0):
            for i, j, n in contacts:
                for a, sign in ((i, 1.0), (j, -1.0)):
                    if a < 0:
                        continue
                    into = float(disp[a] @ n) * sign  # < 0: a moves into the other body
                    if into < 0:
                        disp[a] -= into * sign * n
                        self._stop_along(a, sign * n)
        return disp

    def _stop_along(self, index: int, normal: np.ndarray) -> None:
        """Robot ``index`` stopped by a contact whose normal (toward it) is ``normal``: its velocity into it
        is zeroed (unicycle: v, when it drives into the contact)."""
        if self.omni[index]:
            into = float(self.vel[index] @ normal)
            if into < 0:
                self.vel[index] -= into * normal
        else:
            heading = np.array([math.cos(self.yaw[index]), math.sin(self.yaw[index])])
            if self.vel[index, 0] * float(heading @ normal) < 0:
                self.vel[index, 0] = 0.0

    def contacts(self) -> int:
        """Substeps with any contact, summed over the pair kinds."""
        return int(sum(self.contact_steps.values()))

    def report(self) -> dict:
        """Contacts per pair kind (substeps) and minimum gaps (m, None where no such pair), JSON-ready."""
        return {
            "contacts": self.contacts(),
            "contact_steps": dict(self.contact_steps),
            "min_gap_m": {k: (None if math.isinf(v) else v) for k, v in self.min_gap.items()},
            "substeps": self.substeps,
            "start_moved_m": self.start_moved.tolist(),
        }
