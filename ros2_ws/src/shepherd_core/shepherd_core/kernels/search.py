"""The ``search`` idle rule's kernels: each herder's own coverage map, and the search it drives.

A herder's memory is a square grid of cells over the annulus rho_G + xi/2 <= r <= R + margin
(cell side ``cell`` a.u., ``n`` x ``n`` cells, the grid's lower-left corner at (x0, x0)); each
cell holds the time (s) at which *this herder* last saw all of it. Arrays (float64,
C-contiguous):

  last_seen (B, N, n, n) s: the B x N herders' maps, one per herder row; ``+inf`` marks a cell
    outside the searched annulus (never a waypoint), ``UNSEEN`` one never seen;
  angle (n, n) rad: the bearing of each cell centre about the goal (computed once, portably);
  rate (n, n): how fast each cell's age counts (``search_rim_rate`` on the goal's rim, else 1).

Nothing here reads another herder's row: :func:`search_see` writes row (b, j) from herder (b, j)'s
position only, and :func:`search_idle` reads row (b, j) only, so the rows are bit-identical
whatever the batch holds.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from shepherd_core.kernels.idle import GOLDEN, _toward
from shepherd_core.kernels.numeric import wrap_pi

# The idle rule does not see obstacles: a searching herder that stops getting closer to its
# waypoint (an obstacle's potential holds it) slides sideways, and then gives the cell up.
SLIDE_AFTER = 0.25  # s without progress (2 a.u. of travel at v_H): slide at right angles to the way
PROGRESS = 0.25  # a step counts as progress when it brings the herder this fraction of v_H dt closer
GIVE_UP_AFTER = 2.0  # s without progress (past an obstacle's half length, 5 a.u., twice): stamp the cell, choose again


@njit(cache=True, error_model="numpy")
def search_see(herders, seeing, t, last_seen, grid):
    """Stamp t[b] (s) on every cell that herder (b, j) sees whole now, for the (b, j) marked in
    ``seeing`` (B, N) bool: the cells whose every point is within the sensing radius of the
    herder (centre within xi - cell/sqrt(2)). ``grid``: a :class:`SearchGrid`. In place."""
    x0, cell, n, reach = grid.x0, grid.cell, grid.n, grid.reach
    reach2 = reach * reach
    for b in range(herders.shape[0]):
        for j in range(herders.shape[1]):
            if not seeing[b, j]:
                continue
            hx, hy = herders[b, j, 0], herders[b, j, 1]
            lo_x = max(int(math.floor((hx - reach - x0) / cell)), 0)
            hi_x = min(int(math.floor((hx + reach - x0) / cell)), n - 1)
            lo_y = max(int(math.floor((hy - reach - x0) / cell)), 0)
            hi_y = min(int(math.floor((hy + reach - x0) / cell)), n - 1)
            for iy in range(lo_y, hi_y + 1):
                cy = x0 + (iy + 0.5) * cell - hy
                for ix in range(lo_x, hi_x + 1):
                    cx = x0 + (ix + 0.5) * cell - hx
                    if cx * cx + cy * cy <= reach2 and last_seen[b, j, iy, ix] < np.inf:
                        last_seen[b, j, iy, ix] = t[b]


@njit(cache=True, error_model="numpy")
def search_recall(herders, targets, seeing, sensing_radius, far, recalled, last_seen, grid):
    """Mark the cell of every target that herder (b, j) sees (within ``sensing_radius`` a.u.)
    farther than ``far`` a.u. from the goal centre as recalled (``recalled`` s, older than never
    seen), for the (b, j) marked in ``seeing`` (B, N) bool: a target it saw and left there (it was
    driving another) is what it looks for first when it searches again. Run after
    :func:`search_see`; the mark is cleared when the herder next sees that cell whole without a
    target there. In place."""
    x0, cell, n = grid.x0, grid.cell, grid.n
    xi2, far2 = sensing_radius * sensing_radius, far * far
    for b in range(herders.shape[0]):
        for j in range(herders.shape[1]):
            if not seeing[b, j]:
                continue
            hx, hy = herders[b, j, 0], herders[b, j, 1]
            for k in range(targets.shape[1]):
                tx, ty = targets[b, k, 0], targets[b, k, 1]
                dx, dy = tx - hx, ty - hy
                if dx * dx + dy * dy > xi2 or tx * tx + ty * ty <= far2:
                    continue
                ix, iy = int(math.floor((tx - x0) / cell)), int(math.floor((ty - x0) / cell))
                if 0 <= ix < n and 0 <= iy < n and last_seen[b, j, iy, ix] < np.inf:
                    last_seen[b, j, iy, ix] = recalled


@njit(cache=True, error_model="numpy")
def search_waypoint(last_seen, angle, rate, b, j, t, hx, hy, grid, search, herder_speed):
    """The stale cell (iy, ix) herder (b, j) at (hx, hy) heads for at time t (s), and the time (s)
    at which the next of its other cells turns stale. A cell's age is (t - last_seen) * rate
    (``rate`` (n, n)) less kappa * |bearing - own bearing| (own bearing 2 pi frac(j * GOLDEN): each
    herder looks after the cells about its own bearing first); the cell is stale when that reaches
    ``search.stale`` s. Among the stale cells the herder takes the least -age + w * (distance / v_H)
    (w, kappa = ``search``: a :class:`SearchSettings`), the first in row-major order on a tie;
    (-1, -1) when none is stale. The time is -inf when a cell was stale (the next choice must
    scan again)."""
    x0, cell, n = grid.x0, grid.cell, grid.n
    weight, sector, stale = search.distance_weight, search.sector_weight, search.stale
    own = 2.0 * math.pi * ((j * GOLDEN) % 1.0)
    best_y, best_x, best, next_stale = -1, -1, np.inf, np.inf
    for iy in range(n):
        cy = x0 + (iy + 0.5) * cell - hy
        for ix in range(n):
            seen = last_seen[b, j, iy, ix]
            if not seen < np.inf:
                continue
            off = abs(wrap_pi(angle[iy, ix] - own))
            age = (t - seen) * rate[iy, ix] - sector * off
            if age < stale:
                next_stale = min(next_stale, seen + (stale + sector * off) / rate[iy, ix])
                continue
            cx = x0 + (ix + 0.5) * cell - hx
            score = -age + weight * (math.sqrt(cx * cx + cy * cy) / herder_speed)
            if score < best:
                best_y, best_x, best = iy, ix, score
    return best_y, best_x, (-np.inf if best_y >= 0 else next_stale)


@njit(cache=True, error_model="numpy")
def nearest_cell(last_seen, angle, b, j, hx, hy, grid, below, reach, own, half, outward=0.0):
    """The cell (iy, ix) of herder (b, j)'s map nearest to (hx, hy) among those with
    last_seen < ``below`` s, within ``reach`` a.u. of the goal centre and bearing within ``half`` rad
    of ``own`` rad (the first in row-major order on a tie); (-1, -1) when there is none. With
    ``outward`` w > 0 "nearest" is the least distance - w * (the cell's distance from the goal
    centre), a.u.: a cell 1 a.u. farther out is worth w a.u. of travel."""
    x0, cell, n = grid.x0, grid.cell, grid.n
    best_y, best_x, best = -1, -1, np.inf
    for iy in range(n):
        py = x0 + (iy + 0.5) * cell
        cy = py - hy
        for ix in range(n):
            if not last_seen[b, j, iy, ix] < below:
                continue
            px = x0 + (ix + 0.5) * cell
            r2 = px * px + py * py
            if r2 > reach * reach:
                continue
            if abs(wrap_pi(angle[iy, ix] - own)) > half:
                continue
            cx = px - hx
            score = math.sqrt(cx * cx + cy * cy) - outward * math.sqrt(r2)
            if score < best:
                best_y, best_x, best = iy, ix, score
    return best_y, best_x


@njit(cache=True, error_model="numpy")
def explore_waypoint(last_seen, angle, b, j, n_herders, hx, hy, grid, reach, outward=0.0):
    """The nearest cell (iy, ix) that herder (b, j) at (hx, hy) has never seen (last_seen < 0) in
    its own sector (bearing within pi / n_herders of its fence slot 2 pi j / n_herders) within
    ``reach`` a.u. of the goal centre, ranked with ``outward`` as :func:`nearest_cell` does (the
    far end of the sector first); (-1, -1) when it has seen all of it."""
    own, half = 2.0 * math.pi * j / n_herders, math.pi / n_herders
    return nearest_cell(last_seen, angle, b, j, hx, hy, grid, 0.0, reach, own, half, outward)


@njit(cache=True, error_model="numpy")
def recalled_waypoint(last_seen, angle, b, j, hx, hy, grid, stale):
    """The nearest cell (iy, ix) of herder (b, j)'s map marked recalled, anywhere; (-1, -1) when none
    is. Recalled cells are the ones below -``stale`` s: a never-seen cell holds -stale, a seen one
    a time >= 0, and a recalled one less than -stale (:func:`search_recall`)."""
    return nearest_cell(last_seen, angle, b, j, hx, hy, grid, -stale, np.inf, 0.0, np.pi)


@njit(cache=True, error_model="numpy")
def around_goal(hx, hy, gx, gy, keep, herder_speed, dt):
    """Command (a.u./s) from (hx, hy) to (gx, gy) that never crosses the disc of radius ``keep``
    about the goal centre (rho_G + xi/2: a herder inside the goal would push gathered targets out):
    straight at v_H (:func:`_toward`) where the segment clears the disc; otherwise out of it
    radially if inside, else around it on the side of the shorter arc (tangent plus a radial pull
    toward the circle of radius ``keep`` + 0.5, at most 45 deg inward), until the way is clear."""
    dx, dy = gx - hx, gy - hy
    length2 = dx * dx + dy * dy
    s = -(hx * dx + hy * dy) / length2 if length2 > 0 else 0.0  # the segment's point nearest the centre
    if s > 0.0 and s < 1.0:
        px, py = hx + s * dx, hy + s * dy
        if px * px + py * py < keep * keep:
            r = math.sqrt(hx * hx + hy * hy)
            ex, ey = (hx / r, hy / r) if r > 0 else (1.0, 0.0)
            if r < keep:  # inside: out first, radially (circling in there would push targets out)
                return ex * herder_speed, ey * herder_speed
            side = 1.0 if hx * gy - hy * gx >= 0.0 else -1.0
            k = max(keep + 0.5 - r, -1.0)
            vx, vy = -ey * side + k * ex, ex * side + k * ey
            norm = math.sqrt(vx * vx + vy * vy)
            return vx / norm * herder_speed, vy / norm * herder_speed
    return _toward(hx, hy, gx, gy, herder_speed, dt)


@njit(cache=True, error_model="numpy")
def box_speed(ux, uy, herder_speed):
    """A full-speed command (|u| = v_H, a.u./s) stretched along its direction to the paper's per-axis
    limit: the larger component becomes +-v_H, so the herder moves at v_H / max(|cos|, |sin|), 8 to
    11.3 a.u./s by direction, as the world's saturation allows. Slower commands (arriving) pass."""
    m = max(abs(ux), abs(uy))
    if m > 0.0 and ux * ux + uy * uy >= 0.999 * herder_speed * herder_speed:
        return ux * herder_speed / m, uy * herder_speed / m
    return ux, uy


@njit(cache=True, error_model="numpy")
def search_idle(herders, idle, t, out, fence, motion, follow, keep, maps, grid, search):
    """The ``search`` idle rule's search, for the herders marked in ``idle`` (B, N) bool (those
    that see no target outside the goal beyond ``contain_radius``; limited sensing only): each goes
    at v_H to the centre of the cell it picks in its own map, around the disc of radius ``keep``
    a.u. about the goal (:func:`around_goal`): first a never-seen cell of its own sector within
    ``search.explore`` a.u. of the centre (:func:`explore_waypoint`, far cells first with
    ``search.outward``; kept in either half of its cycle), then, in the inner half, the nearest
    cell where it saw a target and left it
    (:func:`recalled_waypoint`, with ``search_recall``; kept in either half too), and in the outer
    half the stale cell :func:`search_waypoint` picks (recalled cells rank first there); with no such cell, or in
    the inner half of its sweep's breathing cycle (phase f as in ``follow``; ``follow``: a
    :class:`FollowSettings`), it is marked in ``fence`` (B, N) bool instead (the caller sends
    it to its fence slot: without that the gathered targets leak out of the goal within seconds).
    Commands into ``out`` (B, N, 2) a.u./s.
    ``maps`` = (last_seen (B, N, n, n) s, angle (n, n) rad, rate (n, n), next_stale (B, N) s when a
    cell turns stale next (no scan before), waypoint (B, N, 2) int64 cell (iy, ix) or -1, chosen
    (B, N) s when it was chosen, searched (B, N) s of the herder's last search step,
    best_d (B, N) a.u. its least distance to the waypoint so far, improved (B, N) s when that
    last fell, explored (B, N) bool: its sector holds no never-seen cell, so it is not scanned
    again), the last seven written here; t (B,) s. The waypoint is kept while the herder
    searches step after step and has not seen it since choosing it (then a new choice would be
    the same cell, but for the detours around the goal), so the map is scanned once per
    waypoint, not per step. Without progress for SLIDE_AFTER s the herder moves at right angles
    to its way (to its left), after GIVE_UP_AFTER s it stamps the cell as seen and chooses again.
    With ``search.box_speed`` the way to the waypoint is travelled at the per-axis limit
    (:func:`box_speed`).
    """
    last_seen, angle, rate, next_stale, waypoint, chosen, searched, best_d, improved, explored = maps
    herder_speed, dt = motion.herder_speed, motion.dt
    x0, cell = grid.x0, grid.cell
    for b in range(herders.shape[0]):
        for j in range(herders.shape[1]):
            if not idle[b, j]:
                continue
            hx, hy = herders[b, j, 0], herders[b, j, 1]
            f = (j * GOLDEN) % 1.0
            # the sweep's own phase: in its inner half the herder keeps to the fence
            outer = math.cos(2.0 * math.pi * (t[b] / follow.sweep_period + f)) < 0.0
            iy, ix = waypoint[b, j, 0], waypoint[b, j, 1]
            if iy >= 0 and t[b] - improved[b, j] > GIVE_UP_AFTER:
                last_seen[b, j, iy, ix] = t[b]  # out of reach from here: as good as seen
            exploring = iy >= 0 and last_seen[b, j, iy, ix] < 0.0 and search.explore > 0.0
            kept = (
                iy >= 0
                and (outer or exploring)
                and t[b] - searched[b, j] < 1.5 * dt
                and last_seen[b, j, iy, ix] < chosen[b, j]
            )
            if not kept:
                iy, ix = -1, -1
                if search.explore > 0.0 and not explored[b, j]:
                    iy, ix = explore_waypoint(
                        last_seen, angle, b, j, herders.shape[1], hx, hy, grid, search.explore, search.outward
                    )
                    explored[b, j] = iy < 0  # for good: a cell once seen is never unseen again
                if iy < 0 and not outer and search.recalled > -np.inf:  # a target it left: in either half
                    iy, ix = recalled_waypoint(last_seen, angle, b, j, hx, hy, grid, search.stale)
                if iy < 0 and outer and t[b] >= next_stale[b, j]:
                    iy, ix, next_stale[b, j] = search_waypoint(
                        last_seen, angle, rate, b, j, t[b], hx, hy, grid, search, herder_speed
                    )
                waypoint[b, j, 0], waypoint[b, j, 1], chosen[b, j] = iy, ix, t[b]
                best_d[b, j], improved[b, j] = np.inf, t[b]
            searched[b, j] = t[b]
            if iy < 0:
                fence[b, j] = True
                continue
            gx, gy = x0 + (ix + 0.5) * cell, x0 + (iy + 0.5) * cell
            ux, uy = around_goal(hx, hy, gx, gy, keep, herder_speed, dt)
            ox, oy = gx - hx, gy - hy
            d = math.sqrt(ox * ox + oy * oy)
            if d < best_d[b, j] - PROGRESS * herder_speed * dt:
                best_d[b, j], improved[b, j] = d, t[b]
            elif t[b] - improved[b, j] > SLIDE_AFTER:
                ux, uy = -uy, ux
            if search.box_speed > 0.0:
                ux, uy = box_speed(ux, uy, herder_speed)
            out[b, j, 0], out[b, j, 1] = ux, uy
