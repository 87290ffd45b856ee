"""Each herder's own memory of where it has looked: the state of the ``search`` idle rule.

With a sensing radius xi, a herder that sees no target outside the goal must look for one. The
``follow`` rule sweeps an orbit with no memory; ``search`` instead keeps, per herder, a coverage
map of the annulus rho_G + xi/2 <= r <= R + ``search_margin`` (square cells of side ``search_cell`` * xi):
the last time (s) that herder saw each cell whole. Nothing is shared: herder j's map is written
from herder j's own positions (every step it is active, driving or idle) and read only by herder
j; its one other input is its own index (its preferred bearing, see
:func:`shepherd_core.kernels.search.search_waypoint`). A map lives as long as its episode: the
evaluator keeps one :class:`SearchMemory` (B, N) per BatchSim, a herder process one (1, N) per
episode it answers (a restarted process starts with an empty map: it has seen nothing yet).
"""

from __future__ import annotations

import math

import numpy as np

from shepherd_core import portable_math
from shepherd_core.batch_rows import load_rows
from shepherd_core.kernels.records import SearchGrid, SearchSettings
from shepherd_core.kernels.search import search_recall, search_see
from shepherd_core.params import HerdingConfig, Params


RECALL_LEAD = 60.0
"""s: a recalled cell (a target seen and left there) counts this much older than a never-seen one,
so it ranks first (worth 60 s of travel at v_H). Screened against 0.001 s (ties with never seen):
see docs/results.md, sensing with memory."""


class SearchMemory:
    """The coverage maps of B x N herders: ``last_seen`` (B, N, n, n) s (see kernels.search).

    ``shape`` = (B, N); ``sensing_radius`` xi > 0 a.u. The grid covers the square of side
    2 (R + margin) about the goal; cells outside the annulus are never searched (+inf).
    """

    def __init__(self, shape: tuple[int, int], params: Params, herding: HerdingConfig, sensing_radius: float) -> None:
        xi = float(sensing_radius)
        if not xi > 0:
            raise ValueError(f"the search idle rule needs a sensing radius > 0, got {sensing_radius!r}")
        cell = float(herding.search_cell) * xi
        extent = float(params.domain_radius) + float(herding.search_margin)
        n = int(math.ceil(2.0 * extent / cell))
        x0 = -0.5 * n * cell
        centres = x0 + (np.arange(n) + 0.5) * cell
        cx, cy = np.meshgrid(centres, centres)  # [iy, ix]
        r = np.sqrt(cx * cx + cy * cy)
        half_diag = cell / math.sqrt(2.0)
        # A searching herder keeps out of rho_G + xi/2 (the inner radius of follow's sweep): from
        # there it sees the goal's rim band, where targets leak out, and, being outside the goal,
        # its repulsion pushes the targets near the rim inward, not out.
        self.keep = float(params.goal_radius) + 0.5 * xi
        searchable = (r <= extent) & (r >= self.keep)
        self.grid = SearchGrid(float(x0), cell, n, xi - half_diag)
        self.unseen = -float(herding.search_stale)
        self.recalled = self.unseen - RECALL_LEAD
        self.settings = SearchSettings(
            float(herding.search_distance_weight),
            float(herding.search_sector_weight),
            float(herding.search_stale),
            # the own sector is explored out to R + 2 xi; the map's margin beyond it (targets that
            # diffused or were pushed far out) is searched as the other stale cells are
            float(params.domain_radius) + 2.0 * xi if herding.search_explore else 0.0,
            self.recalled if herding.search_recall else -np.inf,
            float(herding.search_outward),
            float(herding.search_box_speed),
        )
        self.angle = np.ascontiguousarray(portable_math.arctan2(cy, cx))
        # Targets leak out of the goal by diffusion: the rim band (cells from which the herder sees
        # into rho_G..rho_G + xi) gets new targets without any herder, the outer cells only from
        # their neighbours; so the rim's age counts search_rim_rate times faster.
        self.rate = np.where(r < self.keep + xi, float(herding.search_rim_rate), 1.0)
        # a cell never seen is stale from the start: as if seen search_stale s before it
        template = np.where(searchable, self.unseen, np.inf)
        self.sensing_radius = xi
        # search_recall: the targets a herder saw and left beyond contain_radius mark their cells
        self.recall_beyond = float(herding.contain_radius) if herding.search_recall else math.inf
        self.last_seen = np.empty((*shape, n, n))
        self.last_seen[...] = template
        self.next_stale = np.full(shape, -np.inf)  # s: no cell of the map turns stale before
        self.waypoint = np.full((*shape, 2), -1, dtype=np.int64)  # the cell (iy, ix) each herder heads for
        self.chosen = np.full(shape, -np.inf)  # s: when it chose it
        self.searched = np.full(shape, -np.inf)  # s: its last step searching
        self.best_d = np.full(shape, np.inf)  # a.u.: its least distance to the waypoint so far
        self.improved = np.full(shape, -np.inf)  # s: when that distance last fell
        self.explored = np.zeros(shape, dtype=bool)  # its own sector holds no cell it has never seen

    ROWS = ("last_seen", "next_stale", "waypoint", "chosen", "searched", "best_d", "improved", "explored")
    """The per-herder arrays (B, N, ...) (:mod:`shepherd_core.batch_rows`)."""

    def load(self, rows: np.ndarray, fresh: "SearchMemory") -> None:
        """The herders of episodes ``rows`` (K,) get the maps of ``fresh`` (a memory of K episodes, same settings)."""
        load_rows(self, fresh, rows, self.ROWS)

    @property
    def maps(self) -> tuple[np.ndarray, ...]:
        """The search kernel's state: (last_seen, angle, rate, next_stale, waypoint, chosen, searched,
        best_d, improved, explored)."""
        return (
            self.last_seen,
            self.angle,
            self.rate,
            self.next_stale,
            self.waypoint,
            self.chosen,
            self.searched,
            self.best_d,
            self.improved,
            self.explored,
        )

    @property
    def shape(self) -> tuple[int, int]:
        """(B, N): the herder rows it holds."""
        return self.last_seen.shape[:2]

    def see(self, herders: np.ndarray, seeing: np.ndarray, times: np.ndarray, targets: np.ndarray) -> None:
        """Record what the herders marked in ``seeing`` (B, N) bool see from ``herders`` (B, N, 2)
        a.u. at ``times`` (B,) s: the cells they see whole, and (``search_recall``) the cells of the
        targets (B, M, 2) a.u. they see beyond ``contain_radius``, marked recalled.
        Idempotent for the same state (a re-answered state changes nothing)."""
        if herders.shape[:2] != self.shape:
            raise ValueError(f"search memory holds {self.shape} herders, got positions of {herders.shape[:2]}")
        herders = np.ascontiguousarray(herders, dtype=float)
        seeing = np.ascontiguousarray(seeing, dtype=bool)
        search_see(herders, seeing, np.ascontiguousarray(times, dtype=float), self.last_seen, self.grid)
        if math.isfinite(self.recall_beyond):
            search_recall(
                herders,
                np.ascontiguousarray(targets, dtype=float),
                seeing,
                self.sensing_radius,
                self.recall_beyond,
                self.recalled,
                self.last_seen,
                self.grid,
            )


def new_memory(
    shape: tuple[int, int], params: Params, herding: HerdingConfig, sensing_radius: float | None
) -> SearchMemory | None:
    """The ``search`` rule's memory for (B, N) herders; None with unlimited sensing (nothing to search)."""
    if sensing_radius is None or not math.isfinite(float(sensing_radius)):
        return None
    return SearchMemory(shape, params, herding, float(sensing_radius))
