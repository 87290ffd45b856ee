"""results/sensing_memory: a quick screen of idle-rule settings on a few seeds, one process.

Runs 10H-100T C=3 episodes with the committed policy in one batch (BatchSim + run_batch, the
evaluator's closed loop) and prints success, mean t_g of the successes and the failed seeds' final
chi. Settings of config/herding.yaml are overridden as key=value. It is for choosing settings, not
for results tables (those come from scripts/evaluate through run.sh).

``--trace`` also prints where the time goes: the mean first step at which chi reaches 0.5, 0.8,
0.9, 0.95, 0.99 and 1, and, at the first chi >= 0.95 of each episode, how many of the targets
still outside some herder had seen (within xi) and how many had ever been in the goal.
``--activity`` prints, per chi band, the fraction of herder-steps driving a target, idle at the
fence and idle elsewhere.

Usage: python experiments/sensing_memory/screen.py --seeds 35,41,76,81,104,144,0,1,2,3,4,5,6,7,8,9 \
           [--xi 2.5 | --xi inf] [--steps 30000] [--trace] [--activity] [idle_behavior=search]
           [search_sector_weight=3 ...]
"""

from __future__ import annotations

import argparse
import math
import time

import numpy as np

from shepherd_core import registry
from shepherd_core.params import load_herding, load_params
from shepherd_core.paths import default_model_path
from shepherd_core.rollout import run_batch
from shepherd_core.selection import select_targets
from shepherd_core.sim import BatchSim


LEVELS = (0.5, 0.8, 0.9, 0.95, 0.99, 1.0)
ACTIVITY_BANDS = (0.0, 0.5, 0.8, 0.9, 0.95, 0.99, 1.01)


class Trace:
    """on_step hook: first step of each chi level per episode, and the outside targets at chi >= 0.95."""

    def __init__(self, sim: BatchSim, xi: float | None) -> None:
        b, m = sim.targets.shape[:2]
        self.xi, self.goal = xi, sim.params.goal_radius
        self.first = {level: np.full(b, -1) for level in LEVELS}
        self.seen, self.was_in = np.zeros((b, m), bool), np.zeros((b, m), bool)
        self.left: dict[int, tuple[int, int, int]] = {}  # episode -> (outside, seen before, ever in)

    def __call__(self, sim: BatchSim) -> None:
        inside = np.hypot(sim.targets[..., 0], sim.targets[..., 1]) <= self.goal
        gap = sim.targets[:, None, :, :] - sim.herders[:, :, None, :]
        near = np.hypot(gap[..., 0], gap[..., 1]).min(axis=1)
        self.seen |= near <= (np.inf if self.xi is None else self.xi)
        self.was_in |= inside
        chi = inside.mean(axis=1)
        steps = np.broadcast_to(np.asarray(sim.metrics.steps), chi.shape)
        for level in LEVELS:
            new = (self.first[level] < 0) & (chi >= level - 1e-9)
            self.first[level][new] = steps[new]
        for b in np.flatnonzero(chi >= 0.95 - 1e-9):
            if b not in self.left:
                out = ~inside[b]
                self.left[int(b)] = (int(out.sum()), int(self.seen[b][out].sum()), int(self.was_in[b][out].sum()))

    def report(self) -> str:
        steps = ", ".join(f"{level:g}: {np.mean(f[f >= 0]):.0f}" for level, f in self.first.items() if (f >= 0).any())
        out, seen, was_in = (sum(v[i] for v in self.left.values()) for i in range(3))
        return (
            f"mean first step at chi >= {steps}; at chi >= 0.95: {out} targets outside, "
            f"{seen} of them seen before, {was_in} ever in the goal"
        )


class Activity:
    """on_step hook: what the herders do while chi is in each band of ACTIVITY_BANDS: the fraction of
    herder-steps driving a target (eq. 10 under the sensing radius), idle at the fence (within
    fence_gap + 1 a.u. of the goal's rim) and idle elsewhere (exploring, searching or following)."""

    def __init__(self, sim: BatchSim, xi: float | None, herding) -> None:
        self.xi, self.params = xi, sim.params
        self.rim = sim.params.goal_radius + float(herding.fence_gap) + 1.0
        self.counts = np.zeros((len(ACTIVITY_BANDS) - 1, 3))

    def __call__(self, sim: BatchSim) -> None:
        _, has = select_targets(sim.herders, sim.targets, self.params, self.xi)
        live = np.broadcast_to(~sim.done[:, None], has.shape)
        at_rim = np.hypot(sim.herders[..., 0], sim.herders[..., 1]) <= self.rim
        chi = (np.hypot(sim.targets[..., 0], sim.targets[..., 1]) <= self.params.goal_radius).mean(axis=1)
        band = np.clip(np.searchsorted(ACTIVITY_BANDS, chi, side="right") - 1, 0, len(ACTIVITY_BANDS) - 2)
        for k, mask in enumerate((live & has, live & ~has & at_rim, live & ~has & ~at_rim)):
            np.add.at(self.counts[:, k], band, mask.sum(axis=1))

    def report(self) -> str:
        rows = []
        for i, c in enumerate(self.counts):
            if c.sum():
                lo, hi = ACTIVITY_BANDS[i], min(ACTIVITY_BANDS[i + 1], 1.0)
                f = c / c.sum()
                rows.append(
                    f"chi {lo:g}..{hi:g}: driving {f[0]:.2f}, idle at the fence {f[1]:.2f}, idle away {f[2]:.2f}"
                )
        return "herder-steps: " + "; ".join(rows)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--seeds", required=True, help="comma-separated seeds")
    ap.add_argument("--xi", type=float, default=2.5, help="sensing radius, a.u. (inf: unlimited)")
    ap.add_argument("--steps", type=int, default=30000)
    ap.add_argument("--trace", action="store_true", help="also print where the time goes (see above)")
    ap.add_argument("--activity", action="store_true", help="also print what the herders do by chi band (see above)")
    ap.add_argument("settings", nargs="*", help="herding.yaml overrides, key=value")
    args = ap.parse_args()
    overrides: dict[str, object] = {"idle_behavior": "search"}
    for item in args.settings:
        key, value = item.split("=", 1)
        overrides[key] = value if key == "idle_behavior" else float(value)
    params, herding = load_params(), load_herding(**overrides)
    controller, _ = registry.make_controller("policy", params, str(default_model_path()))
    seeds = [int(s) for s in args.seeds.split(",")]
    xi = None if math.isinf(args.xi) else args.xi
    start = time.perf_counter()
    sim = BatchSim.sample(params, 10, 100, 3, seeds, args.steps)
    hooks = ([Trace(sim, xi)] if args.trace else []) + ([Activity(sim, xi, herding)] if args.activity else [])
    res = run_batch(sim, controller, sensing_radius=xi, herding=herding, on_step=lambda s: [h(s) for h in hooks])
    t_g = [r.gathering_step for r in res if r.success]
    print(
        f"{overrides} xi {args.xi:g}: {sum(r.success for r in res)}/{len(res)} gathered, "
        f"mean t_g {np.mean(t_g) if t_g else float('nan'):.0f} steps, "
        f"failed (seed, final chi) {[(s, round(r.final_chi, 2)) for s, r in zip(seeds, res) if not r.success]}, "
        f"{time.perf_counter() - start:.0f} s"
    )
    for hook in hooks:
        print(hook.report())


if __name__ == "__main__":
    main()
